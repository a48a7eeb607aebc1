#include "bullet_ground.hpp"

#include <BulletCollision/CollisionDispatch/btManifoldResult.h>
#include <LinearMath/btQuickprof.h>

#include <mutex>

namespace quadfx::sim::detail {
namespace {

// Replaces Bullet's process-wide friction rule. Pure: reads only the two objects and the
// FrictionField of the world that owns the ground.
btScalar combined_friction(const btCollisionObject* body0, const btCollisionObject* body1) {
  if (const FrictionField* field = field_of(body0)) {
    return field->effective_base_mu(static_cast<float>(body1->getFriction()));
  }
  if (const FrictionField* field = field_of(body1)) {
    return field->effective_base_mu(static_cast<float>(body0->getFriction()));
  }
  // Anything else keeps Bullet's own rule (product, clamped to 10).
  return btClamped(body0->getFriction() * body1->getFriction(), btScalar(-10), btScalar(10));
}

// Position-dependent friction (patches): Bullet calls this after adding or refreshing each
// contact point of an object flagged CF_CUSTOM_MATERIAL_CALLBACK.
bool contact_added(btManifoldPoint& cp, const btCollisionObjectWrapper* wrap0, int, int,
                   const btCollisionObjectWrapper* wrap1, int, int) {
  const btCollisionObject* o0 = wrap0->getCollisionObject();
  const btCollisionObject* o1 = wrap1->getCollisionObject();
  const float x = static_cast<float>(0.5 * (cp.getPositionWorldOnA().x() + cp.getPositionWorldOnB().x()));
  if (const FrictionField* f0 = field_of(o0)) {
    cp.m_combinedFriction = f0->effective_mu_at(x, static_cast<float>(o1->getFriction()));
  } else if (const FrictionField* f1 = field_of(o1)) {
    cp.m_combinedFriction = f1->effective_mu_at(x, static_cast<float>(o0->getFriction()));
  }
  return true;
}

void no_profile_enter(const char*) {}
void no_profile_leave() {}

}  // namespace

const FrictionField* field_of(const btCollisionObject* object) {
  if (object == nullptr || object->getUserIndex3() != kGroundTag) return nullptr;
  return static_cast<const FrictionField*>(object->getUserPointer());
}

void install_process_callbacks() {
  static std::once_flag once;
  std::call_once(once, [] {
    gCalculateCombinedFrictionCallback = &combined_friction;
    gContactAddedCallback = &contact_added;
    // Bullet's built-in profiler, where a Bullet build has it (BT_ENABLE_PROFILE), would cost
    // time in every step; quadfx never reads it. Debian's 3.24 compiles it out (measured: no
    // instruction-count difference), so this only matters for other builds.
    btSetCustomEnterProfileZoneFunc(&no_profile_enter);
    btSetCustomLeaveProfileZoneFunc(&no_profile_leave);
  });
}

namespace {

// Height of a level, untransformed quadfx ground plane, or false for any other object.
bool level_ground_height(const btCollisionObject* object, btScalar& height_m) {
  if (field_of(object) == nullptr) return false;
  const btCollisionShape* shape = object->getCollisionShape();
  if (shape == nullptr || shape->getShapeType() != STATIC_PLANE_PROXYTYPE) return false;
  const auto* plane = static_cast<const btStaticPlaneShape*>(shape);
  const btVector3& n = plane->getPlaneNormal();
  const btTransform& t = object->getWorldTransform();
  if (n.x() != 0 || n.y() != 0 || n.z() != 1 || !(t.getBasis() == btMatrix3x3::getIdentity())) return false;
  height_m = t.getOrigin().z() + plane->getPlaneConstant();
  return true;
}

bool narrow_phase_cannot_change_anything(const btBroadphasePair& pair) {
  const auto* a = static_cast<const btCollisionObject*>(pair.m_pProxy0->m_clientObject);
  const auto* b = static_cast<const btCollisionObject*>(pair.m_pProxy1->m_clientObject);
  btScalar ground_z = 0;
  const btBroadphaseProxy* other = nullptr;
  if (level_ground_height(a, ground_z)) {
    other = pair.m_pProxy1;
  } else if (level_ground_height(b, ground_z)) {
    other = pair.m_pProxy0;
  } else {
    return false;
  }
  if (!(other->m_aabbMin.z() - ground_z > kNarrowPhaseSkipClearance_m)) return false;
  // One array per thread, kept between calls: no allocation once it has grown.
  thread_local btManifoldArray manifolds;
  manifolds.resize(0);
  pair.m_algorithm->getAllContactManifolds(manifolds);
  for (int i = 0; i < manifolds.size(); ++i) {
    if (manifolds[i]->getNumContacts() > 0) return false;
  }
  return true;
}

thread_local std::uint64_t skipped = 0;

}  // namespace

std::uint64_t narrow_phases_skipped() noexcept { return skipped; }

void ground_near_callback(btBroadphasePair& pair, btCollisionDispatcher& dispatcher, const btDispatcherInfo& info) {
  if (pair.m_algorithm != nullptr && narrow_phase_cannot_change_anything(pair)) {
    ++skipped;
    return;
  }
  btCollisionDispatcher::defaultNearCallback(pair, dispatcher, info);
}

void attach_friction_field(btCollisionObject& ground, FrictionField& field) {
  install_process_callbacks();
  ground.setFriction(field.base_mu());
  ground.setRestitution(0);
  ground.setUserPointer(&field);
  ground.setUserIndex3(kGroundTag);
  int flags = ground.getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT;
  if (field.num_patches() > 0) {
    flags |= btCollisionObject::CF_CUSTOM_MATERIAL_CALLBACK;
  } else {
    flags &= ~btCollisionObject::CF_CUSTOM_MATERIAL_CALLBACK;
  }
  ground.setCollisionFlags(flags);
}

}  // namespace quadfx::sim::detail
