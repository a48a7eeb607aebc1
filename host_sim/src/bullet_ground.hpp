// Internal (host_sim and its tests): how a quadfx ground carries its friction model in Bullet.
//
// Bullet's friction rule is a process-wide function pointer (gCalculateCombinedFrictionCallback)
// and so is gContactAddedCallback. quadfx installs both once; they are pure functions that read
// the FrictionField a ground object points to (user pointer, tagged in user index 3), so every
// World keeps its own mode, coefficient and patches and worlds can step in parallel.
#pragma once

#include <btBulletCollisionCommon.h>

#include <cstdint>

#include "quadfx/sim/friction.hpp"

namespace quadfx::sim::detail {

inline constexpr int kGroundTag = 0x51D0F1;
inline constexpr int kGroupRobot = 1 << 6;
inline constexpr int kGroupGround = 1 << 7;

/// Installs the friction callbacks (idempotent, thread-safe) and no-op profiler hooks.
void install_process_callbacks();

/// Makes `ground` a static quadfx ground reading `field` (which must outlive it). Call again
/// after adding or removing patches (the position-dependent callback is only enabled with patches).
void attach_friction_field(btCollisionObject& ground, FrictionField& field);

/// The friction field of a quadfx ground, nullptr for any other object.
const FrictionField* field_of(const btCollisionObject* object);

/// Vertical clearance, m, above which ground_near_callback skips a pair's narrow phase: the
/// broadphase box (the shape's box grown by gContactBreakingThreshold, 0.02 m) must start this
/// far above a level quadfx ground plane. Any contact point needs the shape within the
/// manifold's breaking threshold (below 0.02 m for these shapes) of the plane; the convex-plane
/// algorithm's perturbed poses of a box move its points by at most 0.02 m; 0.05 m leaves room.
inline constexpr btScalar kNarrowPhaseSkipClearance_m = 0.05f;

/// Bullet near callback (btCollisionDispatcher::setNearCallback) for worlds with a quadfx
/// ground: Bullet's default, except that the narrow phase of an object-ground pair is skipped
/// when it can change nothing: the pair's collision algorithm exists already (so manifolds are
/// created when Bullet creates them, in Bullet's order), every manifold of that algorithm is
/// empty, the ground is a level plane (normal +z, untransformed) and the object's broadphase
/// box starts more than kNarrowPhaseSkipClearance_m above it. Bullet's narrow phase of such a
/// pair neither adds nor refreshes a point, so skipping it leaves every trajectory bit-identical.
void ground_near_callback(btBroadphasePair& pair, btCollisionDispatcher& dispatcher, const btDispatcherInfo& info);

/// Narrow phases ground_near_callback skipped on the calling thread so far (for tests).
std::uint64_t narrow_phases_skipped() noexcept;

}  // namespace quadfx::sim::detail
