#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "quadfx/fw/policy_core.hpp"
#include "quadfx/fw/reference_controller.hpp"

namespace quadfx::fw {
namespace {

Sensors standing() {
  Sensors s;
  s.q_rad = kGo1.default_q_rad;
  return s;
}

bool within_limits(const JointVec& q) {
  for (int j = 0; j < kNumJoints; ++j) {
    const auto& lim = kGo1.limits[j % 3];
    if (!(q[j] >= lim.q_min_rad && q[j] <= lim.q_max_rad)) return false;
  }
  return true;
}

TEST(ReferenceGait, StanceFeetSweepBackAtCommandedVelocity) {
  ReferenceGains gains;
  gains.k_raibert_s = 0.0f;
  gains.k_velocity_i = 0.0f;
  gains.max_accel_mps2 = 0.0f;
  ReferenceGait ref(kGo1, gains);
  Commands c;
  c.vx_mps = 0.5f;
  c.freq_hz = 2.0f;
  const Sensors s = standing();
  const float dt = 0.005f;
  ref.update(s, c, dt);
  // Follow FL (in stance from phi = 0) for a few steps.
  float prev_x = ref.foot_target_yaw()[0].x();
  for (int i = 0; i < 20; ++i) {
    ref.update(s, c, dt);
    ASSERT_TRUE(ref.in_stance()[0]);
    const float x = ref.foot_target_yaw()[0].x();
    EXPECT_NEAR((x - prev_x) / dt, -0.5f, 1e-3f);
    EXPECT_NEAR(ref.foot_target_yaw()[0].z(),
                -(kGo1.nominal_base_height_m - kGo1.foot_radius_m), 1e-6f);
    prev_x = x;
  }
}

TEST(ReferenceGait, SwingReachesApexAndLandsOnRaibertFoothold) {
  ReferenceGains gains;
  gains.k_raibert_s = 0.0f;
  gains.k_velocity_i = 0.0f;
  gains.max_accel_mps2 = 0.0f;
  ReferenceGait ref(kGo1, gains);
  Commands c;
  c.vx_mps = 0.4f;
  c.freq_hz = 2.0f;
  c.swing_height_m = 0.1f;
  const Sensors s = standing();
  const float dt = 0.005f;
  const float z_stance = -(kGo1.nominal_base_height_m - kGo1.foot_radius_m);
  float max_z = -1.0f;
  float last_swing_x = 0.0f;
  bool saw_touchdown = false;
  bool was_swing = false;
  for (int i = 0; i < 400; ++i) {
    ref.update(s, c, dt);
    const bool swing = !ref.in_stance()[1];  // FR starts in swing
    if (swing) {
      max_z = std::fmax(max_z, ref.foot_target_yaw()[1].z());
      last_swing_x = ref.foot_target_yaw()[1].x();
    } else if (was_swing) {
      saw_touchdown = true;
      const Vec2f fh = commanded_foothold(kGo1, 1, FootholdCommand{0.4f, 0.0f, 0.0f, 0.25f});
      EXPECT_NEAR(last_swing_x, fh.x, 5e-3f);
    }
    was_swing = swing;
  }
  EXPECT_TRUE(saw_touchdown);
  EXPECT_NEAR(max_z - z_stance, 0.1f, 1e-3f);
}

TEST(ReferenceGait, VelocityIntegralSpeedsUpTheSweepWhenTheBodyLags) {
  // Standing sensors: the estimated velocity stays 0 while 0.5 m/s is commanded, so the
  // integral grows at k_vi * 0.5 per second up to its bound.
  ReferenceGains gains;
  gains.k_velocity_i = 1.0f;
  gains.velocity_i_max_mps = 0.3f;
  gains.max_accel_mps2 = 0.0f;
  ReferenceGait ref(kGo1, gains);
  Commands c;
  c.vx_mps = 0.5f;
  const Sensors s = standing();
  for (int i = 0; i < 40; ++i) ref.update(s, c, 0.005f);
  EXPECT_NEAR(ref.velocity_correction().x, 0.5f * 39 * 0.005f, 1e-4f);
  EXPECT_NEAR(ref.velocity_correction().y, 0.0f, 1e-6f);
  for (int i = 0; i < 400; ++i) ref.update(s, c, 0.005f);
  EXPECT_FLOAT_EQ(ref.velocity_correction().x, 0.3f);
  // Stance feet now sweep at 0.8 m/s.
  const int leg = ref.in_stance()[0] ? 0 : 1;
  const float x0 = ref.foot_target_yaw()[leg].x();
  ref.update(s, c, 0.005f);
  if (ref.in_stance()[leg]) {
    EXPECT_NEAR((ref.foot_target_yaw()[leg].x() - x0) / 0.005f, -0.8f, 2e-3f);
  }
}

TEST(ReferenceGait, HeadingHoldTurnsAgainstMeasuredYawRate) {
  // The gyro says the body turns left at 0.2 rad/s while no turn is commanded: the heading
  // error (commanded - estimated) grows negative, so the corrected yaw rate turns right.
  ReferenceGait ref;
  Sensors s = standing();
  s.omega_body_rad_s = {0.0f, 0.0f, 0.2f};
  Commands c;
  for (int i = 0; i < 101; ++i) ref.update(s, c, 0.005f);
  EXPECT_NEAR(ref.heading_error_rad(), -0.2f * 0.5f, 1e-4f);
  for (int i = 0; i < 2000; ++i) ref.update(s, c, 0.005f);
  EXPECT_NEAR(ref.heading_error_rad(), -0.5f, 1e-4f);  // bounded: no wind-up
}

TEST(ReferenceGait, ComHeightOffsetLowersStanceFeetTarget) {
  ReferenceGait ref;
  Commands c;
  c.com_height_offset_m = -0.05f;
  ref.update(standing(), c, 0.005f);
  EXPECT_NEAR(ref.foot_target_yaw()[0].z(),
              -(kGo1.nominal_base_height_m - 0.05f - kGo1.foot_radius_m), 1e-6f);
}

TEST(ReferenceGait, TargetsFiniteAndWithinLimitsForWildCommands) {
  ReferenceGait ref;
  Sensors s = standing();
  s.projected_gravity = {0.3f, -0.2f, -0.9f};
  Commands c;
  const float vals[] = {-10.0f, -1.0f, 0.0f, 2.0f, 50.0f, NAN, INFINITY};
  for (float v : vals) {
    c.vx_mps = v;
    c.vy_mps = -v;
    c.wz_rad_s = v;
    c.freq_hz = v;
    c.duty = v;
    c.com_height_offset_m = v;
    c.swing_height_m = v;
    for (int i = 0; i < 50; ++i) {
      ref.update(s, c, 0.005f);
      ASSERT_TRUE(within_limits(ref.q_ref())) << v;
      for (float t : ref.tau_ff()) ASSERT_TRUE(std::isfinite(t));
    }
  }
}

TEST(ReferenceGait, GravityFeedforwardCarriesTheWeight) {
  ReferenceGait ref;
  Commands c;
  const Sensors s = standing();
  ref.update(s, c, 0.005f);
  // Recover each stance foot's force from tau = J^T f and check they sum to m g downwards.
  LegKinematics kin(kGo1);
  float fz = 0.0f;
  for (int leg = 0; leg < kNumLegs; ++leg) {
    const Mat3 J = kin.jacobian(leg, LegKinematics::leg_angles(s.q_rad, leg));
    const unsigned b = static_cast<unsigned>(joint_index(leg, 0));
    const Vec3 tau(ref.tau_ff()[b], ref.tau_ff()[b + 1], ref.tau_ff()[b + 2]);
    const Vec3 f = J.transpose().inverse() * tau;
    EXPECT_NEAR(f.x(), 0.0f, 1e-3f);
    fz += f.z();
  }
  EXPECT_NEAR(fz, -total_mass_kg(kGo1) * 9.81f, 0.05f);
}

TEST(ReferenceController, StepWritesEveryFieldAndTelemetry) {
  ReferenceController ctl;
  ctl.reset();
  Actuation out;
  out.kp_nm_rad.fill(-1.0f);
  Commands c;
  c.gait = Gait::Pace;
  ctl.step(standing(), c, out);
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_FLOAT_EQ(out.kp_nm_rad[j], ReferenceGains{}.kp_nm_rad);
    EXPECT_FLOAT_EQ(out.kd_nm_s_rad[j], ReferenceGains{}.kd_nm_s_rad);
    EXPECT_EQ(out.qd_des_rad_s[j], ctl.gait().qd_ref()[j]);
  }
  EXPECT_TRUE(within_limits(out.q_des_rad));
  // Standing still, phase 0: stance targets equal the default-pose depth, so close to default.
  for (int j = 0; j < kNumJoints; ++j) EXPECT_NEAR(out.q_des_rad[j], kGo1.default_q_rad[j], 0.3f);
  const Telemetry& t = ctl.telemetry();
  // Pace: FL and RL in phase, FR and RR half a cycle later.
  EXPECT_NEAR(t.foot_phase[0], t.foot_phase[2], 1e-6f);
  EXPECT_NEAR(std::fabs(t.foot_phase[1] - t.foot_phase[0]), 0.5f, 1e-5f);
  JointVec q_ref{};
  ctl.reference_targets(standing(), c, q_ref);
  EXPECT_EQ(q_ref, ctl.gait().q_ref());
}

}  // namespace
}  // namespace quadfx::fw

namespace quadfx::fw {
namespace {

TEST(ReferenceGait, StrideCapLimitsTheSweep) {
  ReferenceGains gains;
  gains.k_velocity_i = 0.0f;
  gains.max_accel_mps2 = 0.0f;
  gains.max_stride_m = 0.32f;
  ReferenceGait ref(kGo1, gains);
  Commands c;
  c.vx_mps = 3.0f;  // 0.75 m per 0.25 s stance at 2 Hz: far beyond the cap
  c.freq_hz = 2.0f;
  ref.update(standing(), c, 0.005f);
  const float x0 = ref.foot_target_yaw()[0].x();
  ref.update(standing(), c, 0.005f);
  ASSERT_TRUE(ref.in_stance()[0]);
  EXPECT_NEAR((ref.foot_target_yaw()[0].x() - x0) / 0.005f, -0.32f / 0.25f, 2e-3f);
}

}  // namespace
}  // namespace quadfx::fw

namespace quadfx::fw {
namespace {

TEST(ReferenceGait, TargetsAreContinuousForEveryGaitAndAcrossGaitSwitches) {
  // Open loop on standing sensors: touchdown and lift-off latch the targets, so the feet never
  // jump, whatever the gait, the speed or a gait change mid-stride.
  const float dt = 0.005f;
  for (int gi = 0; gi < kNumGaits; ++gi) {
    ReferenceGait ref;
    Commands c;
    c.gait = static_cast<Gait>(gi);
    c.vx_mps = 0.8f;
    c.wz_rad_s = 0.3f;
    c.freq_hz = 2.5f;
    std::array<Vec3, kNumLegs> prev{};
    JointVec prev_q{};
    for (int k = 0; k < 800; ++k) {
      if (k == 400) c.gait = static_cast<Gait>((gi + 1) % kNumGaits);  // switch mid-run
      ref.update(standing(), c, dt);
      if (k > 0) {
        for (int leg = 0; leg < kNumLegs; ++leg) {
          const float step = (ref.foot_target_yaw()[leg] - prev[leg]).norm();
          // Fastest legitimate motion: a short swing (pace, 0.12 s) over a capped stride, ~5 m/s
          // with the integral wound up on these standing sensors; a latch bug jumps >= 0.1 m.
          ASSERT_LT(step, 8.0f * dt) << gait_name(static_cast<Gait>(gi)) << " leg " << leg
                                     << " step " << k;
        }
        for (int j = 0; j < kNumJoints; ++j) {
          // Near the edge of the workspace the clamped IK turns joints fast (< 0.3 rad per
          // step seen); a latch bug jumps ~1 rad.
          ASSERT_LT(std::fabs(ref.q_ref()[j] - prev_q[j]), 0.35f)
              << gait_name(static_cast<Gait>(gi)) << " joint " << j << " step " << k << " phi "
              << ref.clock().foot_phase(j / 3);
        }
      }
      prev = ref.foot_target_yaw();
      prev_q = ref.q_ref();
    }
  }
}

TEST(ReferenceGait, BinaryModeScheduleAndTrajectoryDutyOnlyStretchesTheStance) {
  ReferenceGains gains;
  gains.contact_mode = ContactMode::Binary;
  ReferenceGait ref(kGo1, gains);
  Commands c;
  c.gait = Gait::Pace;  // trajectory duty 0.7 by default, schedule duty 0.5
  for (int k = 0; k < 60; ++k) {
    ref.update(standing(), c, 0.005f);
    const float phi = ref.clock().foot_phase(0);
    EXPECT_EQ(ref.desired_contact()[0], phi < 0.5f ? 1.0f : 0.0f);
    EXPECT_EQ(ref.in_stance()[0], phi < gains.min_trajectory_duty[static_cast<int>(Gait::Pace)]);
  }
}

TEST(ReferenceGait, LongerStanceFadesOutWithFrequency) {
  const ReferenceGains gains;  // pace 0.7 up to 3 Hz, commanded duty from 4 Hz
  EXPECT_FLOAT_EQ(trajectory_duty(gains, Gait::Pace, 0.5f, 2.0f), 0.7f);
  EXPECT_FLOAT_EQ(trajectory_duty(gains, Gait::Pace, 0.5f, 3.0f), 0.7f);
  EXPECT_NEAR(trajectory_duty(gains, Gait::Pace, 0.5f, 3.5f), 0.6f, 1e-6f);
  EXPECT_FLOAT_EQ(trajectory_duty(gains, Gait::Pace, 0.5f, 4.0f), 0.5f);
  EXPECT_FLOAT_EQ(trajectory_duty(gains, Gait::Trot, 0.5f, 2.0f), 0.5f);   // no longer stance
  EXPECT_FLOAT_EQ(trajectory_duty(gains, Gait::Bound, 0.8f, 2.0f), 0.8f);  // never shorter
  EXPECT_FLOAT_EQ(trajectory_duty(gains, Gait::Pronk, 0.5f, NAN), 0.7f);   // bad input: full

  // The gait itself: at 4 Hz a pace foot lifts off where the schedule says.
  ReferenceGait ref(kGo1, gains);
  Commands c;
  c.gait = Gait::Pace;
  c.freq_hz = 4.0f;
  for (int k = 0; k < 60; ++k) {
    ref.update(standing(), c, 0.005f);
    const float phi = ref.clock().foot_phase(0);
    if (std::fabs(phi - 0.5f) > 0.02f) {
      EXPECT_EQ(ref.in_stance()[0], phi < 0.5f) << "phi " << phi;
    }
  }
}

}  // namespace
}  // namespace quadfx::fw
