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

TEST(PolicyCore, ZeroActionIsTheReferenceGait) {
  PolicyCore core;
  float obs[kPolicyObsSize];
  Commands c;
  c.vx_mps = 0.5f;
  const Sensors s = standing();
  core.prepare(s, c, obs);
  const float zero[kActionSize] = {};
  Actuation out;
  core.apply(zero, out);
  EXPECT_EQ(out.q_des_rad, core.q_ref());
  EXPECT_FLOAT_EQ(out.kp_nm_rad[0], core.reference().gains().kp_nm_rad);
  EXPECT_EQ(out.tau_ff_nm, core.reference().tau_ff());
  EXPECT_EQ(core.telemetry().policy_steps, 1u);
  // The observation carries the reference's phase and contact.
  EXPECT_FLOAT_EQ(obs[PolicyObsLayout::kDesiredContact], core.reference().desired_contact()[0]);
  // ... and the velocity command as shaped (first step from rest: one step of the rate limit).
  EXPECT_FLOAT_EQ(obs[PolicyObsLayout::kCommandVel], core.config().command_accel_mps2 * Rates::kPolicyDt);
}

TEST(PolicyCore, VelocityCommandIsRateLimitedForEverythingDownstream) {
  PolicyConfig cfg;
  cfg.command_accel_mps2 = 1.0f;
  cfg.heading_gain = 0.0f;  // the yaw rate passes through (HeadingHold* below)
  PolicyCore core(kGo1, cfg);
  float obs[kPolicyObsSize];
  float est[kEstimatorInputSize];
  Commands c;
  c.vx_mps = 0.5f;
  c.vy_mps = -0.1f;
  const Sensors s = standing();
  const float dv = cfg.command_accel_mps2 * Rates::kPolicyDt;  // 0.02 m/s per policy step
  for (int k = 1; k <= 30; ++k) {
    core.estimator_input(s, c, est);
    // The estimator sees the command of the last prepare() (built before it, as in training).
    EXPECT_NEAR(est[EstimatorInputLayout::kCommandVel], std::min(0.5f, dv * static_cast<float>(k - 1)), 1e-5f);
    core.prepare(s, c, obs);
    EXPECT_NEAR(obs[PolicyObsLayout::kCommandVel], std::min(0.5f, dv * static_cast<float>(k)), 1e-5f) << k;
    EXPECT_NEAR(obs[PolicyObsLayout::kCommandVel + 1], std::max(-0.1f, -dv * static_cast<float>(k)), 1e-5f);
    EXPECT_NEAR(core.shaped_velocity().x, obs[PolicyObsLayout::kCommandVel], 1e-6f);
  }
  // Other commands pass through unchanged.
  c.wz_rad_s = 0.3f;
  c.vx_mps = std::nanf("");  // non-finite: the shaped command stays where it was
  core.prepare(s, c, obs);
  EXPECT_FLOAT_EQ(obs[PolicyObsLayout::kCommandVel], 0.5f);
  c.vx_mps = INFINITY;
  core.prepare(s, c, obs);
  EXPECT_FLOAT_EQ(obs[PolicyObsLayout::kCommandVel], 0.5f);
  EXPECT_FLOAT_EQ(obs[PolicyObsLayout::kCommandVel + 2], 0.3f);
  // Down again at the same rate, and reset starts from rest.
  c.vx_mps = 0.0f;
  core.prepare(s, c, obs);
  EXPECT_NEAR(obs[PolicyObsLayout::kCommandVel], 0.5f - dv, 1e-5f);
  core.reset();
  EXPECT_EQ(core.shaped_velocity().x, 0.0f);
  // 0 turns the shaping off.
  cfg.command_accel_mps2 = 0.0f;
  PolicyCore raw(kGo1, cfg);
  c.vx_mps = 1.5f;
  raw.prepare(s, c, obs);
  EXPECT_FLOAT_EQ(obs[PolicyObsLayout::kCommandVel], 1.5f);
}

// Sensors of a level base turning at `wz` rad/s about the world vertical.
Sensors turning(float wz) {
  Sensors s = standing();
  s.omega_body_rad_s = {0.0f, 0.0f, wz};
  return s;
}

TEST(PolicyCore, HeadingHoldTurnsTheYawCommandAgainstTheHeadingError) {
  PolicyConfig cfg;
  cfg.heading_gain = 1.0f;
  cfg.heading_error_max_rad = 0.5f;
  cfg.heading_wz_max_rad_s = 1.0f;
  PolicyCore core(kGo1, cfg);
  float obs[kPolicyObsSize];
  Commands c;  // wz 0: hold the heading
  // The base yaws at 0.2 rad/s: after k policy steps the heading error is -0.2 * 0.02 k rad and
  // the command the policy sees is gain times that, until the error is held at -0.5 rad.
  for (int k = 1; k <= 200; ++k) {
    core.prepare(turning(0.2f), c, obs);
    const float e = std::max(-0.5f, -0.2f * Rates::kPolicyDt * static_cast<float>(k));
    EXPECT_NEAR(obs[PolicyObsLayout::kCommandVel + 2], e, 1e-4f) << k;
    EXPECT_NEAR(core.held_yaw_rate(), e, 1e-4f);
  }
  // A commanded turn that the base follows is no error: the command passes through.
  PolicyCore follow(kGo1, cfg);
  c.wz_rad_s = 0.5f;
  for (int k = 1; k <= 50; ++k) follow.prepare(turning(0.5f), c, obs);
  EXPECT_NEAR(obs[PolicyObsLayout::kCommandVel + 2], 0.5f, 1e-5f);
  // Clipped to the command range; reset clears the error.
  PolicyCore stuck(kGo1, cfg);
  c.wz_rad_s = 0.9f;
  for (int k = 1; k <= 50; ++k) stuck.prepare(turning(0.0f), c, obs);
  EXPECT_FLOAT_EQ(obs[PolicyObsLayout::kCommandVel + 2], 1.0f);
  stuck.reset();
  stuck.prepare(turning(0.9f), c, obs);
  EXPECT_NEAR(obs[PolicyObsLayout::kCommandVel + 2], 0.9f, 1e-5f);
}

TEST(PolicyCore, HeadingHoldReadsTheYawRateAboutTheWorldVertical) {
  // Base pitched nose-down by 90 degrees, g_b = (1, 0, 0): the world vertical is body -x, so
  // omega_x = -0.3 is a yaw rate of +0.3 and omega_z turns about a horizontal axis.
  PolicyConfig cfg;
  cfg.heading_gain = 2.0f;
  PolicyCore core(kGo1, cfg);
  float obs[kPolicyObsSize];
  Sensors s = standing();
  s.projected_gravity = {1.0f, 0.0f, 0.0f};
  s.omega_body_rad_s = {-0.3f, 0.0f, 0.7f};  // the z rate is about a horizontal axis now
  Commands c;
  core.prepare(s, c, obs);
  EXPECT_NEAR(core.held_yaw_rate(), 2.0f * (-0.3f * Rates::kPolicyDt), 1e-5f);
}

TEST(PolicyCore, HeadingErrorFollowsTheEulerHeadingThroughATrotsRollAndPitch) {
  // Roll and pitch oscillating a quarter period apart at a 2 Hz gait (phi = a sin wt, theta =
  // a cos wt) with the heading psi = r t: the IMU's rates and gravity come from the ZYX Euler
  // kinematics. The heading error, integrated every control period, must follow psi; the rate
  // about the world vertical alone drifts by the mean of -phi_dot sin(theta), a^2 w / 2 =
  // 0.016 rad/s here (0.08 rad in 5 s).
  for (const float r : {0.0f, 0.3f, -0.3f}) {
    PolicyConfig cfg;
    cfg.heading_gain = 0.0f;
    cfg.heading_error_max_rad = 10.0f;
    PolicyCore core(kGo1, cfg);
    float obs[kPolicyObsSize];
    Actuation out;
    Commands c;
    c.wz_rad_s = r;  // commanded as followed: the error stays 0
    const double a = 0.05, w = 2.0 * 3.14159265358979 * 2.0;
    const int periods = static_cast<int>(5.0f / Rates::kControlDt);
    for (int k = 0; k < periods; ++k) {
      const double t = (k + 0.5) * Rates::kControlDt;  // mid-period rates
      const double phi = a * std::sin(w * t), theta = a * std::cos(w * t);
      const double phi_d = a * w * std::cos(w * t), theta_d = -a * w * std::sin(w * t), psi_d = r;
      Sensors s = standing();
      s.projected_gravity = {static_cast<float>(std::sin(theta)), static_cast<float>(-std::sin(phi) * std::cos(theta)),
                             static_cast<float>(-std::cos(phi) * std::cos(theta))};
      s.omega_body_rad_s = {static_cast<float>(phi_d - psi_d * std::sin(theta)),
                            static_cast<float>(theta_d * std::cos(phi) + psi_d * std::sin(phi) * std::cos(theta)),
                            static_cast<float>(-theta_d * std::sin(phi) + psi_d * std::cos(phi) * std::cos(theta))};
      if (k % Rates::kDecimation == 0) core.prepare(s, c, obs);
      else core.control_step(s, c, out);
    }
    EXPECT_NEAR(core.heading_error_rad(), 0.0f, 0.01f) << "r " << r;
  }
}

TEST(PolicyCore, HeadingHoldOffPassesTheYawRateThrough) {
  PolicyConfig cfg;
  cfg.heading_gain = 0.0f;
  PolicyCore core(kGo1, cfg);
  float obs[kPolicyObsSize];
  Commands c;
  c.wz_rad_s = 0.25f;
  for (int k = 0; k < 20; ++k) core.prepare(turning(0.0f), c, obs);
  EXPECT_FLOAT_EQ(obs[PolicyObsLayout::kCommandVel + 2], 0.25f);
}

TEST(PolicyCore, ResidualIsScaledClippedAndLimited) {
  PolicyConfig cfg;
  cfg.action_scale_rad = 0.5f;  // large enough to push a joint past its limit
  PolicyCore core(kGo1, cfg);
  float obs[kPolicyObsSize];
  core.prepare(standing(), Commands{}, obs);
  float a[kActionSize] = {};
  a[0] = 0.5f;       // FL hip +0.25 rad
  a[1] = 10.0f;      // FL thigh: clipped to 3 -> +1.5
  a[2] = -1.0f;      // FL calf -0.5
  a[3] = NAN;        // ignored
  a[5] = 100.0f;     // FR calf: clipped, then held at the calf's upper limit
  Actuation out;
  core.apply(a, out);
  const JointVec& r = core.q_ref();
  EXPECT_NEAR(out.q_des_rad[0], r[0] + 0.25f, 1e-6f);
  EXPECT_NEAR(out.q_des_rad[1], r[1] + 1.5f, 1e-6f);
  EXPECT_NEAR(out.q_des_rad[2], r[2] - 0.5f, 1e-6f);
  EXPECT_FLOAT_EQ(out.q_des_rad[3], r[3]);
  EXPECT_FLOAT_EQ(out.q_des_rad[5], kGo1.limits[2].q_max_rad);
  EXPECT_FLOAT_EQ(core.last_action()[0], 0.5f);
  EXPECT_FLOAT_EQ(core.last_action()[1], 3.0f);
  EXPECT_FLOAT_EQ(core.last_action()[3], 0.0f);
  EXPECT_FLOAT_EQ(core.last_action()[5], 3.0f);
  // The next observation carries the clipped action.
  core.prepare(standing(), Commands{}, obs);
  EXPECT_FLOAT_EQ(obs[PolicyObsLayout::kLastAction + 1], 3.0f);
  // And so does the estimator input, with the phase the observation just used.
  float in[kEstimatorInputSize];
  core.estimator_input(standing(), Commands{}, in);
  EXPECT_FLOAT_EQ(in[EstimatorInputLayout::kLastAction + 1], 3.0f);
  EXPECT_FLOAT_EQ(in[EstimatorInputLayout::kPhaseSin], obs[PolicyObsLayout::kPhaseSin]);
}

TEST(PolicyCore, ClockAdvancesOnePolicyStepPerPrepare) {
  PolicyCore core;
  float obs[kPolicyObsSize];
  Commands c;
  c.freq_hz = 2.5f;
  for (int i = 0; i < 11; ++i) core.prepare(standing(), c, obs);
  // First prepare starts the clock at 0; ten more advance by 10 * 2.5 * 0.02 = 0.5 cycle.
  EXPECT_NEAR(core.reference().clock().global_phase(), 0.5f, 1e-5f);
  core.reset();
  EXPECT_EQ(core.telemetry().policy_steps, 0u);
  EXPECT_EQ(core.last_action()[0], 0.0f);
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

TEST(PolicyCore, ReferenceAtControlRateAdvancesOneControlPeriodPerCall) {
  PolicyConfig cfg;
  cfg.reference_at_control_rate = true;
  PolicyCore core(kGo1, cfg);
  Commands c;
  c.freq_hz = 2.0f;
  float obs[kPolicyObsSize];
  const float zero[kActionSize] = {};
  float a[kActionSize] = {};
  a[4] = 1.0f;
  Actuation out;
  core.prepare(standing(), c, obs);  // first update: clock at 0
  core.apply(a, out);
  for (int k = 0; k < 3; ++k) {
    core.control_step(standing(), c, out);
    // The held residual rides on the moving reference.
    EXPECT_NEAR(out.q_des_rad[4], core.q_ref()[4] + 0.25f, 1e-6f);
  }
  core.prepare(standing(), c, obs);
  core.apply(zero, out);
  // 4 control periods of 5 ms at 2 Hz: g = 0.04 = one policy period, as without sub-steps.
  EXPECT_NEAR(core.reference().clock().global_phase(), 4 * 0.005f * 2.0f, 1e-6f);
  EXPECT_EQ(core.telemetry().policy_steps, 2u);
}

TEST(PolicyCore, ClockRightWhetherOrNotControlStepIsCalled) {
  // A caller that never calls control_step() still gets one policy period per prepare().
  PolicyConfig cfg;
  cfg.reference_at_control_rate = true;
  PolicyCore core(kGo1, cfg);
  Commands c;
  c.freq_hz = 2.0f;
  float obs[kPolicyObsSize];
  for (int i = 0; i < 6; ++i) core.prepare(standing(), c, obs);
  EXPECT_NEAR(core.reference().clock().global_phase(), 5 * 0.02f * 2.0f, 1e-5f);
  // Mixed: 1 control step then prepare is still one period.
  Actuation out;
  core.control_step(standing(), c, out);
  core.prepare(standing(), c, obs);
  EXPECT_NEAR(core.reference().clock().global_phase(), 6 * 0.02f * 2.0f, 1e-5f);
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
