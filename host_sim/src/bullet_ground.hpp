// Internal (host_sim and its tests): how a quadfx ground carries its friction model in Bullet.
//
// Bullet's friction rule is a process-wide function pointer (gCalculateCombinedFrictionCallback)
// and so is gContactAddedCallback. quadfx installs both once; they are pure functions that read
// the FrictionField a ground object points to (user pointer, tagged in user index 3), so every
// World keeps its own mode, coefficient and patches and worlds can step in parallel.
#pragma once

#include <btBulletCollisionCommon.h>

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

}  // namespace quadfx::sim::detail
