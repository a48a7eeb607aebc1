// World: robot model against the firmware kinematics, actuators, sensors, truth, friction
// bookkeeping, determinism and parallel stepping.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <thread>

#include "bullet_ground.hpp"
#include "quadfx/fw/kinematics.hpp"
#include "quadfx/sim/stand_controller.hpp"
#include "quadfx/sim/world.hpp"

namespace quadfx::sim {
namespace {

// Foot centre in the base frame from the world's truth.
fw::Vec3 foot_in_base(const GroundTruth& gt, int leg) {
  const auto& q = gt.base_quat_wxyz;
  const float w = q[0], x = q[1], y = q[2], z = q[3];
  // Rotation matrix of the unit quaternion (base -> world); apply its transpose.
  fw::Mat3 r;
  r << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
       2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
       2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  const auto& p = gt.feet[static_cast<std::size_t>(leg)].pos_world_m;
  const auto& b = gt.base_pos_world_m;
  return r.transpose() * fw::Vec3(p[0] - b[0], p[1] - b[1], p[2] - b[2]);
}

TEST(World, FeetAgreeWithFirmwareKinematics) {
  World world(WorldConfig{});
  const fw::LegKinematics kin(fw::kGo1);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> d(-0.4f, 0.4f);
  for (int trial = 0; trial < 10; ++trial) {
    ResetOptions o;
    o.roll_rad = d(rng);
    o.pitch_rad = d(rng);
    o.yaw_rad = 4 * d(rng);
    for (float& v : o.q_offset_rad) v = d(rng);
    world.reset(o);
    const GroundTruth& gt = world.truth();
    for (int leg = 0; leg < fw::kNumLegs; ++leg) {
      const fw::Vec3 expected = kin.foot_position(leg, fw::LegKinematics::leg_angles(gt.q_rad, leg));
      const fw::Vec3 got = foot_in_base(gt, leg);
      EXPECT_NEAR((got - expected).norm(), 0.0f, 2e-4f) << "trial " << trial << " leg " << leg;
    }
  }
}

TEST(World, ResetPutsTheLowestFootOnTheGround) {
  World world(WorldConfig{});
  float lowest = 1.0f;
  for (const FootTruth& f : world.truth().feet) lowest = std::min(lowest, f.pos_world_m[2]);
  EXPECT_NEAR(lowest, fw::kGo1.foot_radius_m, 1e-4f);
  EXPECT_NEAR(world.default_pose_height_m(), world.truth().base_pos_world_m[2], 1e-6f);
}

TEST(World, StandingContactForcesCarryTheWeight) {
  World world(WorldConfig{});
  StandController stand;
  fw::Actuation a;
  for (int k = 0; k < 400; ++k) {
    stand.step(world.sensors(), fw::Commands{}, a);
    world.apply(a);
    world.step();
  }
  const GroundTruth& gt = world.truth();
  float fz = 0.0f;
  for (const FootTruth& f : gt.feet) {
    EXPECT_TRUE(f.in_contact);
    fz += f.normal_force_n;
    EXPECT_LT(std::hypot(f.contact_vel_world_mps[0], f.contact_vel_world_mps[1]), 1e-3f);
  }
  EXPECT_NEAR(fz, fw::total_mass_kg(fw::kGo1) * 9.81f, 0.02f * fw::total_mass_kg(fw::kGo1) * 9.81f);
  EXPECT_EQ(gt.num_collisions, 0);
  EXPECT_FALSE(gt.fallen);
  const fw::Sensors& s = world.sensors();
  EXPECT_NEAR(s.projected_gravity[2], -1.0f, 1e-3f);
  for (int j = 0; j < fw::kNumJoints; ++j) EXPECT_FLOAT_EQ(s.q_rad[static_cast<std::size_t>(j)], gt.q_rad[static_cast<std::size_t>(j)]);
}

TEST(World, FootFrictionOpposesTheSlide) {
  // Land while moving forward at 0.6 m/s: the ground's friction on the feet points backwards
  // and is bounded by the effective mu times the normal force.
  WorldConfig c;
  c.mu = 0.2f;
  c.combine = CombineMode::Multiply;
  World world(c);
  ResetOptions o;
  o.base_lin_vel_world_mps = {0.6f, 0.0f, 0.0f};
  world.reset(o);
  StandController stand;
  fw::Actuation a;
  double fx = 0.0, fn = 0.0;
  for (int k = 0; k < 20; ++k) {
    stand.step(world.sensors(), fw::Commands{}, a);
    world.apply(a);
    world.step();
    for (const FootTruth& f : world.truth().feet) {
      fx += f.friction_force_world_n[0];
      fn += f.normal_force_n;
      const float ft = std::hypot(f.friction_force_world_n[0], f.friction_force_world_n[1]);
      EXPECT_LE(ft, 0.2f * f.normal_force_n * 1.05f + 0.5f) << "step " << k;
    }
  }
  EXPECT_LT(fx, -0.1 * fn) << "friction should brake the slide";
  EXPECT_LT(world.truth().base_lin_vel_world_mps[0], 0.6f);
}

TEST(World, EffectiveMuFollowsModePatchesAndSwitches) {
  WorldConfig c;
  c.mu = 0.2f;
  c.combine = CombineMode::Average;
  c.patches.push_back({1.0f, 2.0f, 0.6f});
  c.switches.push_back({0.05, 0.4f});
  World world(c);
  EXPECT_FLOAT_EQ(world.truth().effective_mu_under_base, 0.6f);
  ResetOptions on_patch;
  on_patch.x_m = 1.5f;
  world.reset(on_patch);
  EXPECT_FLOAT_EQ(world.truth().effective_mu_under_base, 0.8f);
  for (const FootTruth& f : world.truth().feet) EXPECT_FLOAT_EQ(f.effective_mu, 0.8f);
  world.reset();
  for (int k = 0; k < 20; ++k) world.step();  // passes t = 0.05 s
  EXPECT_FLOAT_EQ(world.truth().effective_mu_under_base, 0.7f);
  world.set_mu(0.05f);
  EXPECT_FLOAT_EQ(world.friction().effective_base_mu(), 0.525f);
  world.set_combine(CombineMode::Multiply);
  EXPECT_FLOAT_EQ(world.friction().effective_base_mu(), 0.05f);
  world.reset();  // back to the configured floor
  EXPECT_FLOAT_EQ(world.friction().effective_base_mu(), 0.6f);
}

TEST(World, RejectsBadConfigsWithTheReason) {
  WorldConfig c;
  c.mu = 0.0f;
  try {
    World w(c);
    FAIL() << "mu = 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mu must be > 0"), std::string::npos) << e.what();
  }
  c.mu = 1.0f;
  c.patches.push_back({2.0f, 1.0f, 0.5f});
  EXPECT_NE(validate(c).find("patch 0"), std::string::npos);
  c.patches.clear();
  c.randomisation.latency_physics_steps = 99;
  EXPECT_NE(validate(c).find("latency"), std::string::npos);
}

fw::Actuation feed_forward(float tau_nm) {
  fw::Actuation a;
  a.tau_ff_nm.fill(tau_nm);
  return a;
}

TEST(Actuators, TorqueLimitAndStrengthScaling) {
  WorldConfig c;
  c.randomisation.motor_strength_min = 0.5f;
  c.randomisation.motor_strength_max = 0.5f;
  World world(c);
  world.apply(feed_forward(10.0f));
  world.step();
  for (float t : world.truth().tau_nm) EXPECT_FLOAT_EQ(t, 5.0f);
  world.reset();  // at rest again: the torque-speed envelope does not bite
  world.apply(feed_forward(1000.0f));
  world.step();
  for (int j = 0; j < fw::kNumJoints; ++j) {
    EXPECT_FLOAT_EQ(std::fabs(world.truth().tau_nm[static_cast<std::size_t>(j)]),
                    fw::kGo1.limits[static_cast<std::size_t>(j % 3)].tau_max_nm);
  }
}

TEST(Actuators, DrivingTorqueVanishesAtTheSpeedLimitBrakingDoesNot) {
  World world(WorldConfig{});
  ResetOptions o;
  o.height_offset_m = 0.3f;  // in the air
  const float qd_max = fw::kGo1.limits[0].qd_max_rad_s;
  o.qd_rad_s[0] = qd_max;        // FL hip at the speed limit
  o.qd_rad_s[3] = 0.5f * qd_max;  // FR hip at half of it
  o.qd_rad_s[6] = -qd_max;       // RL hip backwards at the limit
  world.reset(o);
  world.apply(feed_forward(20.0f));
  world.step();
  const auto& tau = world.truth().tau_nm;
  EXPECT_FLOAT_EQ(tau[0], 0.0f);
  EXPECT_NEAR(tau[3], 0.5f * fw::kGo1.limits[0].tau_max_nm, 1e-3f);  // envelope, not the 20 Nm asked
  EXPECT_FLOAT_EQ(tau[6], 20.0f);                                   // braking: full
}

TEST(Actuators, LatencyDelaysTheCommandByWholePhysicsSteps) {
  WorldConfig c;
  c.randomisation.latency_physics_steps = 3;
  World world(c);
  world.apply(feed_forward(1.0f));
  world.step();
  world.apply(feed_forward(2.0f));
  for (int k = 0; k < 3; ++k) {
    world.step();
    EXPECT_FLOAT_EQ(world.truth().tau_nm[0], 1.0f) << "step " << k;
  }
  world.step();
  EXPECT_FLOAT_EQ(world.truth().tau_nm[0], 2.0f);
}

TEST(Sensors, NoiseHasTheConfiguredSpreadAndTruthHasNone) {
  WorldConfig c;
  c.randomisation.gyro_noise_rad_s = 0.1f;
  c.randomisation.joint_pos_noise_rad = 0.01f;
  World world(c);
  StandController stand;
  fw::Actuation a;
  double sum2_gyro = 0.0, sum2_q = 0.0;
  const int n = 400;
  for (int k = 0; k < n; ++k) {
    stand.step(world.sensors(), fw::Commands{}, a);
    world.apply(a);
    world.step();
    const double e = world.sensors().omega_body_rad_s[0] - world.truth().base_omega_body_rad_s[0];
    const double eq = world.sensors().q_rad[4] - world.truth().q_rad[4];
    sum2_gyro += e * e;
    sum2_q += eq * eq;
  }
  EXPECT_NEAR(std::sqrt(sum2_gyro / n), 0.1, 0.015);
  EXPECT_NEAR(std::sqrt(sum2_q / n), 0.01, 0.0015);
}

// A short stand with the same seed gives bit-identical truth, whether two worlds step one
// after the other or in parallel threads.
GroundTruth stand_for(World& world, int steps) {
  StandController stand;
  fw::Actuation a;
  for (int k = 0; k < steps; ++k) {
    stand.step(world.sensors(), fw::Commands{}, a);
    world.apply(a);
    world.step();
  }
  return world.truth();
}

TEST(World, DeterministicAndSafeToStepInParallel) {
  WorldConfig c;
  c.randomisation.gyro_noise_rad_s = 0.05f;
  ResetOptions o;
  o.roll_rad = 0.1f;
  o.height_offset_m = 0.02f;
  World a(c), b(c);
  a.reset(o);
  b.reset(o);
  const GroundTruth seq = stand_for(a, 300);
  World c1(c), c2(c);
  c1.reset(o);
  c2.reset(o);
  GroundTruth r1, r2;
  std::thread t1([&] { r1 = stand_for(c1, 300); });
  std::thread t2([&] { r2 = stand_for(c2, 300); });
  t1.join();
  t2.join();
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(seq.base_pos_world_m[static_cast<std::size_t>(k)], r1.base_pos_world_m[static_cast<std::size_t>(k)]);
    EXPECT_EQ(seq.base_pos_world_m[static_cast<std::size_t>(k)], r2.base_pos_world_m[static_cast<std::size_t>(k)]);
  }
  EXPECT_EQ(seq.q_rad, r1.q_rad);
  EXPECT_EQ(seq.q_rad, r2.q_rad);
  (void)b;
}

TEST(World, ResetReplaysAnEpisodeExactly) {
  // Without sensor noise, an episode after reset() is bit-identical to the first one.
  WorldConfig c;
  ResetOptions o;
  o.pitch_rad = 0.05f;
  o.height_offset_m = 0.03f;
  World world(c);
  world.reset(o);
  const GroundTruth first = stand_for(world, 300);
  world.reset(o);
  const GroundTruth again = stand_for(world, 300);
  EXPECT_EQ(first.base_pos_world_m, again.base_pos_world_m);
  EXPECT_EQ(first.q_rad, again.q_rad);
  EXPECT_EQ(first.time_s, again.time_s);
}

TEST(World, KneelingReportsLimbCollisions) {
  // Thighs straight down, calves pointing forward and slightly up from the knee: the knees
  // (thigh and calf capsules) are lower than the feet and rest on the ground.
  World world(WorldConfig{});
  ResetOptions o;
  for (int leg = 0; leg < fw::kNumLegs; ++leg) {
    const auto hip = static_cast<std::size_t>(fw::joint_index(leg, 0));
    o.q_offset_rad[hip + 1] = -fw::kGo1.default_q_rad[hip + 1];         // thigh q = 0
    o.q_offset_rad[hip + 2] = -1.75f - fw::kGo1.default_q_rad[hip + 2];  // calf q = -1.75
  }
  o.height_offset_m = 0.05f;  // drop from above the feet-on-ground height
  world.reset(o);
  fw::Actuation hold;
  hold.q_des_rad = world.truth().q_rad;
  hold.kp_nm_rad.fill(40.0f);
  hold.kd_nm_s_rad.fill(1.0f);
  int limb = 0;
  for (int k = 0; k < 200; ++k) {
    world.apply(hold);
    world.step();
    for (int leg = 0; leg < fw::kNumLegs; ++leg) {
      limb += world.truth().thigh_collision[static_cast<std::size_t>(leg)] ||
              world.truth().calf_collision[static_cast<std::size_t>(leg)];
    }
  }
  EXPECT_GT(limb, 100);
  // Standing normally has none (checked in StandingContactForcesCarryTheWeight).
}

TEST(World, NarrowPhaseSkipIsBitIdentical) {
  // Dropped from 0.15 m with a 1.2 rad roll, the robot hits the floor with its feet, tips onto
  // the side (trunk and thigh contacts) and lies there; the swinging legs leave the floor and
  // come back. Every physics step's truth must be the same bits with and without skipping the
  // narrow phase of pairs that cannot touch, and the skip must have happened.
  WorldConfig with_skip;
  with_skip.randomisation.motor_strength_min = 0.8f;  // arbitrary strengths, the same draw
  WorldConfig without_skip = with_skip;
  without_skip.skip_idle_narrow_phase = false;
  ResetOptions o;
  o.roll_rad = 1.2f;
  o.height_offset_m = 0.15f;
  World a(with_skip), b(without_skip);
  a.reset(o);
  b.reset(o);
  StandController stand_a, stand_b;
  fw::Actuation act_a, act_b;
  const std::uint64_t skipped_before = detail::narrow_phases_skipped();
  int trunk_or_thigh_contacts = 0;
  for (int k = 0; k < 600; ++k) {
    stand_a.step(a.sensors(), fw::Commands{}, act_a);
    stand_b.step(b.sensors(), fw::Commands{}, act_b);
    a.apply(act_a);
    b.apply(act_b);
    a.step();
    b.step();
    const GroundTruth& ta = a.truth();
    const GroundTruth& tb = b.truth();
    ASSERT_EQ(ta.base_pos_world_m, tb.base_pos_world_m) << "step " << k;
    ASSERT_EQ(ta.base_quat_wxyz, tb.base_quat_wxyz) << "step " << k;
    ASSERT_EQ(ta.base_lin_vel_world_mps, tb.base_lin_vel_world_mps) << "step " << k;
    ASSERT_EQ(ta.q_rad, tb.q_rad) << "step " << k;
    ASSERT_EQ(ta.qd_rad_s, tb.qd_rad_s) << "step " << k;
    ASSERT_EQ(ta.contact_points, tb.contact_points) << "step " << k;
    for (std::size_t leg = 0; leg < static_cast<std::size_t>(fw::kNumLegs); ++leg) {
      ASSERT_EQ(ta.feet[leg].normal_force_n, tb.feet[leg].normal_force_n) << "step " << k;
      ASSERT_EQ(ta.feet[leg].friction_force_world_n, tb.feet[leg].friction_force_world_n) << "step " << k;
      ASSERT_EQ(ta.thigh_collision[leg], tb.thigh_collision[leg]) << "step " << k;
      trunk_or_thigh_contacts += ta.thigh_collision[leg] ? 1 : 0;
    }
    ASSERT_EQ(ta.trunk_collision, tb.trunk_collision) << "step " << k;
    trunk_or_thigh_contacts += ta.trunk_collision ? 1 : 0;
  }
  EXPECT_GT(trunk_or_thigh_contacts, 50);  // the skipped pairs did touch at times
  // Trunk and four thighs clear of the floor for most of the drop: hundreds of skips.
  EXPECT_GT(detail::narrow_phases_skipped() - skipped_before, 300u);
}

}  // namespace
}  // namespace quadfx::sim
