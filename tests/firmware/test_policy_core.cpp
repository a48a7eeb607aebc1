// PolicyCore: the residual on the reference gait, command shaping, the heading hold and the
// clock (one policy step per prepare, one control period per control_step).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "quadfx/fw/policy_core.hpp"

namespace quadfx::fw {
namespace {

Sensors standing() {
  Sensors s;
  s.q_rad = kGo1.default_q_rad;
  return s;
}

// Heading hold off, error unbounded: heading_error_rad() is the integrated heading rate alone.
PolicyConfig unheld_unbounded() {
  PolicyConfig cfg;
  cfg.heading_gain = 0.0f;
  cfg.heading_error_max_rad = 10.0f;
  return cfg;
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
  cfg.position_gain = 0.0f;  // the velocity too (PositionHold* below)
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

TEST(PolicyCore, PositionHoldAddsTheIntegratedVelocityErrorToTheCommand) {
  PolicyConfig cfg;
  cfg.command_accel_mps2 = 0.0f;  // the caller's command as it is
  cfg.heading_gain = 0.0f;
  cfg.position_gain = 1.0f;
  cfg.position_error_max_m = 0.5f;
  cfg.position_v_max_mps = 0.3f;
  cfg.position_v_max_along_mps = 0.3f;  // as across (PositionHoldBoundsTheCorrectionAlongThePath)
  PolicyCore core(kGo1, cfg);
  float obs[kPolicyObsSize];
  Commands c;
  c.vx_mps = 0.5f;
  // The base stands (odometry 0) while told 0.5 m/s: the error grows 0.5 m/s x 0.02 s per
  // policy step, and each step's command carries gain times the error of the steps before,
  // clipped to 0.3 m/s.
  for (int k = 1; k <= 60; ++k) {
    core.prepare(standing(), c, obs);
    const float before = std::min(0.5f, 0.5f * Rates::kPolicyDt * static_cast<float>(k - 1));
    EXPECT_NEAR(core.held_velocity_correction().x, std::min(0.3f, before), 1e-4f) << k;
    EXPECT_NEAR(obs[PolicyObsLayout::kCommandVel], 0.5f + std::min(0.3f, before), 1e-4f) << k;
    EXPECT_NEAR(core.held_velocity_correction().y, 0.0f, 1e-6f);
    EXPECT_NEAR(core.position_error_m().x, std::min(0.5f, 0.5f * Rates::kPolicyDt * static_cast<float>(k)), 1e-4f);
  }
  EXPECT_FLOAT_EQ(core.position_error_m().x, 0.5f);  // held at position_error_max_m
  // The path turns at the commanded yaw rate (0.5 rad/s; the base stands, so the heading error
  // psi_ref - psi grows by as much), and the error turns the other way in its frame:
  // e' = e + a (e_y, -e_x) + (v_cmd - v) dt, a = wz dt. The correction goes to the body's frame,
  // turned by the heading error: (c dx - s dy, s dx + c dy).
  PolicyCore turn(kGo1, cfg);
  c.wz_rad_s = 0.5f;
  double ex = 0.0, ey = 0.0;
  for (int k = 1; k <= 20; ++k) {
    turn.prepare(standing(), c, obs);
    const double he = 0.5 * Rates::kPolicyDt * k;
    EXPECT_NEAR(turn.heading_error_rad(), he, 1e-5);
    EXPECT_NEAR(turn.held_velocity_correction().x, std::cos(he) * ex - std::sin(he) * ey, 1e-4) << k;
    EXPECT_NEAR(turn.held_velocity_correction().y, std::sin(he) * ex + std::cos(he) * ey, 1e-4) << k;
    const double a = 0.5 * Rates::kPolicyDt;
    const double nx = ex + a * ey + 0.5 * Rates::kPolicyDt, ny = ey - a * ex;
    ex = nx;
    ey = ny;
  }
  EXPECT_NEAR(turn.position_error_m().x, ex, 1e-4);
  EXPECT_NEAR(turn.position_error_m().y, ey, 1e-4);
  EXPECT_LT(turn.position_error_m().y, -0.01f);
  // Off (gain 0): the command passes through and nothing is integrated.
  cfg.position_gain = 0.0f;
  PolicyCore off(kGo1, cfg);
  c.wz_rad_s = 0.0f;
  for (int k = 1; k <= 10; ++k) off.prepare(standing(), c, obs);
  EXPECT_FLOAT_EQ(obs[PolicyObsLayout::kCommandVel], 0.5f);
  EXPECT_EQ(off.held_velocity_correction().x, 0.0f);
  EXPECT_EQ(off.position_error_m().x, 0.0f);
  core.reset();
  EXPECT_EQ(core.position_error_m().x, 0.0f);
  EXPECT_EQ(core.held_velocity_correction().x, 0.0f);
}

TEST(PolicyCore, PositionHoldBoundsTheCorrectionAlongThePath) {
  // The same standing base told to go forward and sideways in both directions: across the
  // path the correction reaches position_v_max_mps, along it position_v_max_along_mps.
  PolicyConfig cfg;
  cfg.command_accel_mps2 = 0.0f;
  cfg.heading_gain = 0.0f;
  cfg.position_gain = 1.0f;
  cfg.position_error_max_m = 0.5f;
  cfg.position_v_max_mps = 0.3f;
  cfg.position_v_max_along_mps = 0.15f;
  for (const float sign : {1.0f, -1.0f}) {
    PolicyCore core(kGo1, cfg);
    float obs[kPolicyObsSize];
    Commands c;
    c.vx_mps = sign * 0.5f;
    c.vy_mps = sign * 0.5f;
    for (int k = 1; k <= 60; ++k) {
      core.prepare(standing(), c, obs);
      const float before = std::min(0.5f, 0.5f * Rates::kPolicyDt * static_cast<float>(k - 1));
      EXPECT_NEAR(core.held_velocity_correction().x, sign * std::min(0.15f, before), 1e-4f) << k;
      EXPECT_NEAR(core.held_velocity_correction().y, sign * std::min(0.3f, before), 1e-4f) << k;
    }
    EXPECT_NEAR(obs[PolicyObsLayout::kCommandVel], sign * 0.65f, 1e-4f);
    EXPECT_NEAR(obs[PolicyObsLayout::kCommandVel + 1], sign * 0.8f, 1e-4f);
    // The error itself is not bounded by the correction's limit: it keeps integrating to
    // position_error_max_m.
    EXPECT_FLOAT_EQ(core.position_error_m().x, sign * 0.5f);
  }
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
    PolicyCore core(kGo1, unheld_unbounded());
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

TEST(PolicyCore, HeadingErrorFollowsAnAttitudeTurnedByTheSampledRates) {
  // The simulator (and a gyro read once per period) turns the body by each period's rate over
  // that period: R_k = R_{k-1} exp([w_k] dt), and the sample of period k is (w_k, gravity of
  // R_k). With roll and pitch rates in phase, as a trot's diagonal pairs give them (1 rad/s at
  // 3 Hz), the ZYX heading rate read at the end of each period alone adds dt/2 w_x w_y per
  // period, 0.023 rad in 18 s; at the attitude halfway through the period it follows the
  // heading. A yaw-rate component at twice the gait's frequency turns the heading by as much
  // as the error must follow.
  for (const double wz_amp : {0.0, 0.5}) {
    PolicyCore core(kGo1, unheld_unbounded());
    float obs[kPolicyObsSize];
    Actuation out;
    const Commands c;
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
    const double w = 2.0 * 3.14159265358979 * 3.0, dt = Rates::kControlDt;
    const int periods = static_cast<int>(18.0 / dt);
    core.prepare(standing(), c, obs);  // at rest: the first policy step integrates a whole policy period
    for (int k = 1; k <= periods; ++k) {
      const double t = k * dt;
      const Eigen::Vector3d rate(std::cos(w * t), std::cos(w * t + 0.3), wz_amp * std::cos(2.0 * w * t + 1.0));
      r = r * Eigen::AngleAxisd(rate.norm() * dt, rate.normalized()).toRotationMatrix();
      const Eigen::Vector3d g = r.transpose() * Eigen::Vector3d(0.0, 0.0, -1.0);
      Sensors s = standing();
      s.projected_gravity = {static_cast<float>(g.x()), static_cast<float>(g.y()), static_cast<float>(g.z())};
      s.omega_body_rad_s = {static_cast<float>(rate.x()), static_cast<float>(rate.y()), static_cast<float>(rate.z())};
      if (k % Rates::kDecimation == 0) core.prepare(s, c, obs);
      else core.control_step(s, c, out);
    }
    const double psi = std::atan2(r(1, 0), r(0, 0));
    if (wz_amp > 0.0) {
      EXPECT_GT(std::fabs(psi), 0.05) << "the case turns the heading";
    }
    EXPECT_NEAR(core.heading_error_rad(), -psi, 0.002) << "yaw-rate amplitude " << wz_amp;
    // The reference gait's heading loop reads the same rate (its error: command minus heading).
    EXPECT_NEAR(core.reference().heading_error_rad(), -psi, 0.002) << "yaw-rate amplitude " << wz_amp;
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

// The feet's loads for the hold's odometry are read from the joint torques in the control
// ticks, not in the policy tick (prepare()) after them, which weighs the feet with the loads
// of the control tick before. A caller without control_step() gets them read in prepare().
// Here the control ticks see loaded feet and the policy ticks unloaded ones.
TEST(PolicyCore, HoldOdometryLoadsAreReadInTheControlTicks) {
  PolicyConfig cfg;  // the defaults: the hold on, the load floor on its odometry alone
  ASSERT_GT(cfg.position_gain, 0.0f);
  ASSERT_GT(cfg.reference.odometry_load_floor_n, 0.0f);
  ASSERT_TRUE(cfg.reference.odometry_load_hold_only);
  // The calves bent 0.15 rad past the pose: the PD pushes the feet down (loads above the
  // floor); bent 0.15 rad less, it lifts them (no load).
  auto sensors = [](int k, float calf) {
    Sensors s = standing();
    for (int j = 0; j < kNumJoints; ++j) s.qd_rad_s[j] = 0.2f * std::sin(0.7f * static_cast<float>(k + j));
    for (unsigned leg = 0; leg < static_cast<unsigned>(kNumLegs); ++leg)
      s.q_rad[3 * leg + 2] = kGo1.default_q_rad[3 * leg + 2] + calf;
    return s;
  };
  Commands c;
  c.vx_mps = 0.5f;
  float obs[kPolicyObsSize];
  Actuation out;
  PolicyCore stepped(kGo1, cfg), plain(kGo1, cfg);
  int moved_in_prepare = 0;
  for (int k = 0; k < 12; ++k) {
    const Vec3 before = stepped.reference().state_estimator().hold_velocity();
    stepped.prepare(sensors(k, 0.15f), c, obs);
    if (k > 0 && stepped.reference().state_estimator().hold_velocity() != before) ++moved_in_prepare;
    for (int m = 0; m < 3; ++m) stepped.control_step(sensors(k, -0.15f), c, out);
    plain.prepare(sensors(k, 0.15f), c, obs);  // no control ticks: its own (absent) loads
    EXPECT_EQ(plain.reference().state_estimator().hold_velocity(), Vec3::Zero()) << k;
  }
  EXPECT_GE(moved_in_prepare, 10);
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
