// Friction semantics: a foot-sized body on a tilted quadfx ground slides exactly when
// tan(angle) exceeds the effective coefficient, in both combine modes and on patches.
#include <gtest/gtest.h>

#include <btBulletDynamicsCommon.h>

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include <cmath>
#include <memory>

#include "bullet_ground.hpp"
#include "quadfx/fw/robot.hpp"
#include "quadfx/sim/friction.hpp"

namespace quadfx::sim {
namespace {

// A foot-sized box (edge = foot diameter, mass = foot mass) on a quadfx ground, on the same
// solver path as the robot (btMultiBody, multibody constraint solver). The plane is tilted by
// `angle_rad` about +y relative to gravity: the box first settles on the level plane for
// 0.5 s, then gravity turns by the angle (physically the same as tilting the plane). Placing a
// box exactly on an already tilted plane kicks it to ~0.2 m/s on the first contact in Bullet,
// which would test the transient instead of the friction law. Returns the distance slid in
// `seconds` after the tilt.
double slide_distance_m(FrictionField& field, double angle_rad, double seconds = 2.0) {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  btMultiBodyDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  const double g = 9.81;
  world.setGravity(btVector3(0, 0, static_cast<btScalar>(-g)));

  btStaticPlaneShape plane(btVector3(0, 0, 1), 0);
  btCollisionObject ground;
  ground.setCollisionShape(&plane);
  detail::attach_friction_field(ground, field);
  world.addCollisionObject(&ground, detail::kGroupGround, detail::kGroupRobot);

  const float half = fw::kGo1.foot_radius_m;
  const float mass = fw::kGo1.foot_mass_kg;
  btBoxShape box(btVector3(half, half, half));
  btVector3 inertia;
  box.calculateLocalInertia(mass, inertia);
  btMultiBody body(0, mass, inertia, false, false);
  body.setLinearDamping(0);
  body.setAngularDamping(0);
  const btTransform start(btQuaternion::getIdentity(), btVector3(0, 0, half));
  body.setBaseWorldTransform(start);
  body.finalizeMultiDof();
  world.addMultiBody(&body);
  btMultiBodyLinkCollider collider(&body, -1);
  collider.setCollisionShape(&box);
  collider.setFriction(kFootMaterialMu);
  collider.setWorldTransform(start);
  world.addCollisionObject(&collider, detail::kGroupRobot, detail::kGroupGround);
  body.setBaseCollider(&collider);

  constexpr double kDt = 0.005;
  for (int i = 0; i < 100; ++i) world.stepSimulation(kDt, 0, kDt);
  const btVector3 settled = body.getBasePos();
  world.setGravity(btVector3(static_cast<btScalar>(g * std::sin(angle_rad)), 0,
                             static_cast<btScalar>(-g * std::cos(angle_rad))));
  const int steps = static_cast<int>(seconds / kDt);
  for (int i = 0; i < steps; ++i) world.stepSimulation(kDt, 0, kDt);
  const double d = (body.getBasePos() - settled).length();

  world.removeCollisionObject(&collider);
  world.removeMultiBody(&body);
  world.removeCollisionObject(&ground);
  return d;
}

// Just below: tan(angle) = 0.97 mu_eff must hold (Bullet creeps ~1-3 mm in 2 s there);
// just above: 1.03 mu_eff must slide (a = g cos(angle) (tan - mu): decimetres in 2 s). Measured
// with this setup the threshold is sharp to +-1 %.
void expect_threshold(FrictionField& field, float mu_eff) {
  const double below = std::atan(0.97 * mu_eff);
  const double above = std::atan(1.03 * mu_eff);
  EXPECT_LT(slide_distance_m(field, below), 0.005) << "slid below tan(angle) = mu_eff = " << mu_eff;
  EXPECT_GT(slide_distance_m(field, above), 0.05) << "held above tan(angle) = mu_eff = " << mu_eff;
}

TEST(FrictionModel, CombineRules) {
  EXPECT_FLOAT_EQ(combine_mu(CombineMode::Average, 0.2f), 0.6f);
  EXPECT_FLOAT_EQ(combine_mu(CombineMode::Multiply, 0.2f), 0.2f);
  EXPECT_FLOAT_EQ(combine_mu(CombineMode::Average, 0.05f), 0.525f);
  CombineMode m = CombineMode::Average;
  EXPECT_TRUE(parse_combine_mode("multiply", m));
  EXPECT_EQ(m, CombineMode::Multiply);
  EXPECT_FALSE(parse_combine_mode("max", m));
  EXPECT_EQ(m, CombineMode::Multiply);
}

TEST(FrictionModel, PatchesOverrideTheBaseFloorLaterWins) {
  FrictionField f(1.0f, CombineMode::Multiply);
  ASSERT_TRUE(f.add_patch({2.0f, 4.0f, 0.1f}));
  ASSERT_TRUE(f.add_patch({3.0f, 5.0f, 0.3f}));
  EXPECT_FLOAT_EQ(f.ground_mu_at(1.99f), 1.0f);
  EXPECT_FLOAT_EQ(f.ground_mu_at(2.0f), 0.1f);
  EXPECT_FLOAT_EQ(f.ground_mu_at(3.5f), 0.3f);
  EXPECT_FLOAT_EQ(f.ground_mu_at(5.0f), 1.0f);
  f.set_mode(CombineMode::Average);
  EXPECT_FLOAT_EQ(f.effective_mu_at(2.5f), 0.55f);
}

TEST(FrictionSlope, MultiplyModeSlidesAtTheCoulombCoefficient) {
  FrictionField field(0.3f, CombineMode::Multiply);
  expect_threshold(field, 0.3f);
}

TEST(FrictionSlope, AverageModeSlidesAtTheMeanWithTheFoot) {
  FrictionField field(0.2f, CombineMode::Average);  // (0.2 + 1.0) / 2 = 0.6
  expect_threshold(field, 0.6f);
}

TEST(FrictionSlope, ModesCoexistInOneProcess) {
  // Alternate two fields with different modes: each keeps its own rule (no global state).
  FrictionField avg(0.4f, CombineMode::Average);   // 0.7
  FrictionField mul(0.4f, CombineMode::Multiply);  // 0.4
  const double angle = std::atan(0.55);            // between the two
  EXPECT_LT(slide_distance_m(avg, angle), 0.005);
  EXPECT_GT(slide_distance_m(mul, angle), 0.05);
  EXPECT_LT(slide_distance_m(avg, angle), 0.005);
}

TEST(FrictionSlope, PatchUnderTheBodyDecides) {
  // The box starts near x = 0; a patch over it lowers the coefficient from 1.0 to 0.25.
  FrictionField field(1.0f, CombineMode::Multiply);
  ASSERT_TRUE(field.add_patch({-0.5f, 10.0f, 0.25f}));
  expect_threshold(field, 0.25f);
  FrictionField elsewhere(1.0f, CombineMode::Multiply);
  ASSERT_TRUE(elsewhere.add_patch({5.0f, 10.0f, 0.25f}));
  EXPECT_LT(slide_distance_m(elsewhere, std::atan(0.5)), 0.005);
}

}  // namespace
}  // namespace quadfx::sim
