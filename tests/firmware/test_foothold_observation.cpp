#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <cstring>
#include <set>
#include <string>

#include "quadfx/fw/foothold.hpp"
#include "quadfx/fw/observation.hpp"
#include "quadfx/fw/state_estimator.hpp"

namespace quadfx::fw {
namespace {

TEST(Foothold, NominalPointIsHipProjectionPlusThighOffset) {
  const Vec2f fl = nominal_stance_point(kGo1, 0);
  const Vec2f rr = nominal_stance_point(kGo1, 3);
  EXPECT_FLOAT_EQ(fl.x, 0.1881f);
  EXPECT_FLOAT_EQ(fl.y, 0.04675f + 0.08f);
  EXPECT_FLOAT_EQ(rr.x, -0.1881f);
  EXPECT_FLOAT_EQ(rr.y, -(0.04675f + 0.08f));
}

TEST(Foothold, RaibertKnownAnswers) {
  // vx 0.5 m/s, stance 0.25 s: half the stance stride is 0.0625 m ahead of the hip.
  FootholdCommand c{0.5f, 0.0f, 0.0f, 0.25f};
  for (int leg = 0; leg < kNumLegs; ++leg) {
    const Vec2f r = nominal_stance_point(kGo1, leg);
    const Vec2f p = commanded_foothold(kGo1, leg, c);
    EXPECT_NEAR(p.x, r.x + 0.0625f, 1e-6f);
    EXPECT_NEAR(p.y, r.y, 1e-6f);
  }
  // Lateral 0.2 m/s, stance 0.2 s: 0.02 m to the left.
  c = FootholdCommand{0.0f, 0.2f, 0.0f, 0.2f};
  EXPECT_NEAR(commanded_foothold(kGo1, 1, c).y, -(0.04675f + 0.08f) + 0.02f, 1e-6f);
  // Yaw 1 rad/s, stance 0.2 s: FL hip (x 0.1881, y 0.12675) moves at (-0.12675, 0.1881).
  c = FootholdCommand{0.0f, 0.0f, 1.0f, 0.2f};
  const Vec2f fl = commanded_foothold(kGo1, 0, c);
  EXPECT_NEAR(fl.x, 0.1881f - 0.12675f * 0.1f, 1e-6f);
  EXPECT_NEAR(fl.y, 0.12675f + 0.1881f * 0.1f, 1e-6f);
  // Feedback: measured 0.7 vs commanded 0.5 with gain 0.1 s: 0.02 m further ahead.
  c = FootholdCommand{0.5f, 0.0f, 0.0f, 0.25f};
  const Vec2f fb = commanded_foothold(kGo1, 2, c, Vec2f{0.7f, -0.1f}, 0.1f);
  EXPECT_NEAR(fb.x, -0.1881f + 0.0625f + 0.02f, 1e-6f);
  EXPECT_NEAR(fb.y, 0.12675f - 0.01f, 1e-6f);
}

TEST(Attitude, FromProjectedGravity) {
  // Level.
  Attitude a = attitude_from_gravity({0.0f, 0.0f, -1.0f});
  EXPECT_NEAR(a.roll_rad, 0.0f, 1e-6f);
  EXPECT_NEAR(a.pitch_rad, 0.0f, 1e-6f);
  // g_b = (sin p, -cos p sin r, -cos p cos r), for r = 0.2, p = -0.3 (nose up).
  const float r = 0.2f, p = -0.3f;
  a = attitude_from_gravity({std::sin(p), -std::cos(p) * std::sin(r), -std::cos(p) * std::cos(r)});
  EXPECT_NEAR(a.roll_rad, r, 1e-5f);
  EXPECT_NEAR(a.pitch_rad, p, 1e-5f);
  // base_to_yaw_aligned maps the projected gravity back to (0, 0, -1).
  const Mat3 R = base_to_yaw_aligned(a);
  const Vec3 g = R * Vec3(std::sin(p), -std::cos(p) * std::sin(r), -std::cos(p) * std::cos(r));
  EXPECT_NEAR(g.x(), 0.0f, 1e-5f);
  EXPECT_NEAR(g.y(), 0.0f, 1e-5f);
  EXPECT_NEAR(g.z(), -1.0f, 1e-5f);
  // Garbage in, level out.
  a = attitude_from_gravity({0.0f, 0.0f, 0.0f});
  EXPECT_EQ(a.roll_rad, 0.0f);
}

TEST(StateEstimator, StanceLegKinematicsGiveBodyVelocity) {
  // Base moving forward at v over feet that roll without slipping: the foot centre moves over
  // the ground at r * omega_foot (omega_foot = qd_thigh + qd_calf here, level body, no hip
  // motion), so relative to the base it moves at v_rel = -v + r (qd1 + qd2) with J qd =
  // (v_rel, 0, 0). With a = J^-1 e_x, qd = v_rel a and v_rel = -v / (1 - r (a1 + a2)).
  LegKinematics kin(kGo1);
  Sensors s;
  s.q_rad = kGo1.default_q_rad;
  const float v = 0.4f;
  const float r = kGo1.foot_radius_m;
  for (int leg = 0; leg < kNumLegs; ++leg) {
    const LegAngles q = LegKinematics::leg_angles(s.q_rad, leg);
    const Vec3 a = kin.jacobian(leg, q).inverse() * Vec3(1.0f, 0.0f, 0.0f);
    ASSERT_NEAR(a.x(), 0.0f, 1e-3f);  // a pure x motion of the foot needs no abduction rate
    const float v_rel = -v / (1.0f - r * (a.y() + a.z()));
    const Vec3 qd = v_rel * a;
    LegKinematics::set_leg_angles(s.qd_rad_s, leg, LegAngles{qd.x(), qd.y(), qd.z()});
  }
  StateEstimator est(kGo1, 0.05f);
  const LegVec w{1.0f, 0.0f, 0.0f, 1.0f};
  for (int i = 0; i < 200; ++i) est.update(s, w, 0.005f);
  EXPECT_NEAR(est.estimate().v_yaw_mps.x(), v, 1e-3f);
  EXPECT_NEAR(est.estimate().v_yaw_mps.y(), 0.0f, 1e-3f);
  // The filter lags: one update from rest covers dt / (tau + dt) of the way.
  StateEstimator fresh(kGo1, 0.05f);
  fresh.update(s, w, 0.005f);
  EXPECT_NEAR(fresh.estimate().v_yaw_mps.x(), v * 0.005f / 0.055f, 1e-4f);
  // No stance foot: the estimate holds.
  const LegVec none{0.0f, 0.0f, 0.0f, 0.0f};
  est.update(s, none, 0.005f);
  EXPECT_NEAR(est.estimate().v_yaw_mps.x(), v, 1e-3f);
}

// Joint rates with which foot `leg`, rolling without slipping, says the base moves forward at
// v (level body, no rotation; the construction of StanceLegKinematicsGiveBodyVelocity).
void set_foot_says(Sensors& s, int leg, float v) {
  LegKinematics kin(kGo1);
  const Vec3 a = kin.jacobian(leg, LegKinematics::leg_angles(s.q_rad, leg)).inverse() * Vec3(1.0f, 0.0f, 0.0f);
  const float v_rel = -v / (1.0f - kGo1.foot_radius_m * (a.y() + a.z()));
  const Vec3 qd = v_rel * a;
  LegKinematics::set_leg_angles(s.qd_rad_s, leg, LegAngles{qd.x(), qd.y(), qd.z()});
}

TEST(StateEstimator, FootSpreadSeesAFootThatSlides) {
  Sensors s;
  s.q_rad = kGo1.default_q_rad;
  const LegVec diag{1.0f, 0.0f, 0.0f, 1.0f};
  StateEstimator est(kGo1, 0.05f);
  // Both stance feet agree: no spread.
  set_foot_says(s, 0, 0.5f);
  set_foot_says(s, 3, 0.5f);
  est.update(s, diag, 0.005f);
  EXPECT_NEAR(est.estimate().foot_spread_mps, 0.0f, 2e-4f);
  const float agree = est.estimate().foot_spread_mps;
  // RR slides back: it says 0.7 m/s where FL says 0.5; each is 0.1 from the mean.
  set_foot_says(s, 3, 0.7f);
  est.update(s, diag, 0.005f);
  const float slide = est.estimate().foot_spread_mps;
  EXPECT_NEAR(slide, 0.1f, 1e-3f);
  // Weights 1 and 1/4: mean 0.54, spread sqrt((0.04^2 + 0.25 * 0.16^2) / 1.25) = 0.08.
  est.update(s, LegVec{1.0f, 0.0f, 0.0f, 0.25f}, 0.005f);
  EXPECT_NEAR(est.estimate().foot_spread_mps, 0.08f, 1e-3f);
  // The window mean covers the updates since the restart; flight updates do not count.
  est.restart_window();
  EXPECT_EQ(est.window_spread(), 0.0f);
  set_foot_says(s, 3, 0.5f);
  est.update(s, diag, 0.005f);
  set_foot_says(s, 3, 0.7f);
  est.update(s, diag, 0.005f);
  est.update(s, LegVec{0.0f, 0.0f, 0.0f, 0.0f}, 0.005f);
  EXPECT_EQ(est.estimate().foot_spread_mps, 0.0f);
  EXPECT_NEAR(est.window_spread(), 0.5f * (agree + slide), 1e-6f);
}

// Joint torques with which foot `leg` presses on the ground with normal force fn_n (the force
// the foot exerts is -fn_n up, tau = J^T f; level body).
void set_foot_load(const Sensors& s, int leg, float fn_n, JointVec& tau) {
  LegKinematics kin(kGo1);
  const Vec3 t = kin.jacobian(leg, LegKinematics::leg_angles(s.q_rad, leg)).transpose() * Vec3(0.0f, 0.0f, -fn_n);
  for (int j = 0; j < kJointsPerLeg; ++j) tau[static_cast<unsigned>(leg * kJointsPerLeg + j)] = t(j);
}

// FL and RR stand still under a base moving at 0.5 m/s and carry 60 N; RL, inside the
// schedule's window too, is in the air and swings (it says 1.5 m/s) and carries 15 N.
void one_foot_in_the_air(Sensors& s, JointVec& tau) {
  s.q_rad = kGo1.default_q_rad;
  set_foot_says(s, 0, 0.5f);
  set_foot_says(s, 3, 0.5f);
  set_foot_says(s, 2, 1.5f);
  set_foot_load(s, 0, 60.0f, tau);
  set_foot_load(s, 3, 60.0f, tau);
  set_foot_load(s, 2, 15.0f, tau);
}

TEST(StateEstimator, LoadFloorDropsFeetThatCarryNothing) {
  // The schedule alone averages the airborne foot in.
  Sensors s;
  JointVec tau{};
  one_foot_in_the_air(s, tau);
  const LegVec window{1.0f, 0.0f, 1.0f, 1.0f};
  StateEstimator schedule_only(kGo1, 0.0f);
  schedule_only.update(s, window, 0.005f);
  EXPECT_NEAR(schedule_only.estimate().v_yaw_mps.x(), (0.5f + 0.5f + 1.5f) / 3.0f, 1e-3f);

  // With the torques, floor 20 N: FL and RR count with weight (60 - 20) / 20 = 2, RL (15 N,
  // below the floor) not at all.
  StateEstimator floored(kGo1, 0.0f);
  floored.update(s, window, 0.005f, &tau, 20.0f);
  EXPECT_NEAR(floored.estimate().v_yaw_mps.x(), 0.5f, 1e-3f);
  EXPECT_NEAR(floored.estimate().stance_weight, 4.0f, 1e-3f);

  // Above the floor the weight grows with the load: RL at 30 N counts a quarter of FL at 60 N;
  // a schedule weight of 1/2 halves it; the weight stops growing at kMaxLoadWeight.
  set_foot_load(s, 2, 30.0f, tau);
  StateEstimator light(kGo1, 0.0f);
  light.update(s, window, 0.005f, &tau, 20.0f);
  EXPECT_NEAR(light.estimate().stance_weight, 4.5f, 1e-3f);
  EXPECT_NEAR(light.estimate().v_yaw_mps.x(), (2.0f * 0.5f + 2.0f * 0.5f + 0.5f * 1.5f) / 4.5f, 1e-3f);
  StateEstimator half(kGo1, 0.0f);
  half.update(s, LegVec{1.0f, 0.0f, 0.5f, 1.0f}, 0.005f, &tau, 20.0f);
  EXPECT_NEAR(half.estimate().stance_weight, 4.25f, 1e-3f);
  set_foot_load(s, 0, 1000.0f, tau);
  StateEstimator heavy(kGo1, 0.0f);
  heavy.update(s, window, 0.005f, &tau, 20.0f);
  EXPECT_NEAR(heavy.estimate().stance_weight, StateEstimator::kMaxLoadWeight + 2.5f, 1e-3f);
  set_foot_load(s, 0, 60.0f, tau);

  // A swinging leg's torque that flips sign every period (+-80 N implied) is not a load: the
  // smaller of the last two readings counts.
  StateEstimator chatter(kGo1, 0.0f);
  for (int i = 0; i < 6; ++i) {
    set_foot_load(s, 2, (i % 2 == 0) ? 80.0f : -80.0f, tau);
    chatter.update(s, window, 0.005f, &tau, 20.0f);
    const float expect = i == 0 ? (2.0f * 0.5f + 2.0f * 0.5f + 3.0f * 1.5f) / 7.0f : 0.5f;
    EXPECT_NEAR(chatter.estimate().v_yaw_mps.x(), expect, 1e-3f) << i;
  }
  // A foot that drops out of the window starts afresh: its first reading counts alone.
  chatter.update(s, LegVec{1.0f, 0.0f, 0.0f, 1.0f}, 0.005f, &tau, 20.0f);
  set_foot_load(s, 2, 80.0f, tau);
  chatter.update(s, window, 0.005f, &tau, 20.0f);
  EXPECT_NEAR(chatter.estimate().stance_weight, 7.0f, 1e-3f);
}

TEST(StateEstimator, LoadFloorForTheHoldAloneLeavesTheScheduleOdometryAsItIs) {
  // One foot in the air. hold_only: the schedule's estimate, stance weight and spread are the
  // floorless ones bit for bit, the hold's velocity the floored one; without hold_only
  // hold_velocity() is the estimate itself.
  Sensors s;
  JointVec tau{};
  one_foot_in_the_air(s, tau);
  const LegVec window{1.0f, 0.0f, 1.0f, 1.0f};
  StateEstimator schedule_only(kGo1, 0.05f), floored(kGo1, 0.05f), split(kGo1, 0.05f);
  for (int i = 0; i < 5; ++i) {
    schedule_only.update(s, window, 0.005f);
    floored.update(s, window, 0.005f, &tau, 20.0f);
    split.update(s, window, 0.005f, &tau, 20.0f, true);
  }
  const StateEstimate& a = schedule_only.estimate();
  const StateEstimate& b = split.estimate();
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(b.v_yaw_mps[k], a.v_yaw_mps[k]) << k;
    EXPECT_EQ(b.v_raw_yaw_mps[k], a.v_raw_yaw_mps[k]) << k;
    EXPECT_EQ(split.hold_velocity()[k], floored.estimate().v_yaw_mps[k]) << k;
    EXPECT_EQ(floored.hold_velocity()[k], floored.estimate().v_yaw_mps[k]) << k;
    EXPECT_EQ(schedule_only.hold_velocity()[k], a.v_yaw_mps[k]) << k;
  }
  EXPECT_EQ(b.stance_weight, a.stance_weight);
  EXPECT_EQ(b.foot_spread_mps, a.foot_spread_mps);
  EXPECT_EQ(split.window_spread(), schedule_only.window_spread());
  EXPECT_NEAR(a.v_raw_yaw_mps.x(), (0.5f + 0.5f + 1.5f) / 3.0f, 1e-3f);  // the airborne foot averaged in
  EXPECT_NEAR(split.hold_velocity().x(), 0.5f * (1.0f - std::pow(1.0f - 0.005f / 0.055f, 5.0f)), 1e-3f);
  // A period in which no foot carries above the floor: the hold's velocity holds.
  const Vec3 before = split.hold_velocity();
  JointVec none{};
  split.update(s, window, 0.005f, &none, 20.0f, true);
  EXPECT_EQ(split.hold_velocity(), before);
  // An update without torques (PolicyCore's policy tick) weighs the hold's velocity with the
  // feet's last loads: what the same update with the same torques gives (the loads have not
  // changed), while the schedule's estimate moves on with it.
  for (int i = 0; i < 2; ++i) split.update(s, window, 0.005f, &tau, 20.0f, true);  // loaded again
  const Vec3 loaded = split.hold_velocity();
  StateEstimator twin = split;
  s.qd_rad_s[0] += 1.0f;
  split.update(s, window, 0.005f, nullptr, 20.0f, true);
  twin.update(s, window, 0.005f, &tau, 20.0f, true);
  EXPECT_NE(split.hold_velocity(), loaded);
  for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(split.hold_velocity()[k], twin.hold_velocity()[k]) << k;
  EXPECT_EQ(split.estimate().v_yaw_mps, twin.estimate().v_yaw_mps);
  // Before any torques the hold's velocity is at rest; hold_only without a floor is the plain
  // estimator.
  StateEstimator fresh(kGo1, 0.05f);
  fresh.update(s, window, 0.005f, nullptr, 20.0f, true);
  EXPECT_EQ(fresh.hold_velocity(), Vec3::Zero());
  EXPECT_NE(fresh.estimate().v_yaw_mps, Vec3::Zero());
  StateEstimator no_floor(kGo1, 0.05f);
  no_floor.update(s, window, 0.005f, nullptr, 0.0f, true);
  EXPECT_EQ(no_floor.hold_velocity(), no_floor.estimate().v_yaw_mps);
}

class ObservationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (int i = 0; i < 3; ++i) {
      s.projected_gravity[i] = 0.1f * static_cast<float>(i + 1);
      s.omega_body_rad_s[i] = 1.0f + static_cast<float>(i);
    }
    for (int j = 0; j < kNumJoints; ++j) {
      s.q_rad[j] = kGo1.default_q_rad[j] + 0.01f * static_cast<float>(j);
      s.qd_rad_s[j] = -0.5f * static_cast<float>(j);
      last_action[j] = 0.1f * static_cast<float>(j) - 0.6f;
    }
    c.vx_mps = 1.5f;
    c.vy_mps = -0.3f;
    c.wz_rad_s = 0.25f;
    c.freq_hz = 3.0f;
    c.duty = 0.45f;
    c.com_height_offset_m = -0.05f;
    c.swing_height_m = 0.12f;
    c.pitch_rad = 0.07f;
    phase = {0.0f, 0.25f, 0.5f, 0.75f};
    contact = {0.9f, 0.8f, 0.7f, 0.6f};
  }
  Sensors s;
  Commands c;
  JointVec last_action{};
  LegVec phase{}, contact{};
};

TEST_F(ObservationTest, PolicyLayoutIndices) {
  float obs[kPolicyObsSize + 1];
  obs[kPolicyObsSize] = 12345.0f;  // guard: nothing written past the end
  build_policy_observation(kGo1, s, c, ObservationContext{&last_action, &phase, &contact, nullptr, nullptr}, obs);
  EXPECT_EQ(obs[kPolicyObsSize], 12345.0f);
  EXPECT_FLOAT_EQ(obs[0], 0.1f);
  EXPECT_FLOAT_EQ(obs[2], 0.3f);
  EXPECT_FLOAT_EQ(obs[3], 1.0f);
  EXPECT_FLOAT_EQ(obs[5], 3.0f);
  EXPECT_FLOAT_EQ(obs[6], 1.5f);
  EXPECT_FLOAT_EQ(obs[7], -0.3f);
  EXPECT_FLOAT_EQ(obs[8], 0.25f);
  EXPECT_FLOAT_EQ(obs[9], 3.0f);
  EXPECT_FLOAT_EQ(obs[10], 0.45f);
  EXPECT_FLOAT_EQ(obs[11], -0.05f);
  EXPECT_FLOAT_EQ(obs[12], 0.12f);
  EXPECT_FLOAT_EQ(obs[13], 0.07f);
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_NEAR(obs[14 + j], 0.01f * static_cast<float>(j), 1e-6f) << j;
    EXPECT_FLOAT_EQ(obs[26 + j], -0.5f * static_cast<float>(j));
    EXPECT_FLOAT_EQ(obs[38 + j], last_action[j]);
  }
  EXPECT_NEAR(obs[50], 0.0f, 1e-6f);
  EXPECT_NEAR(obs[51], 1.0f, 1e-6f);
  EXPECT_NEAR(obs[52], 0.0f, 1e-6f);
  EXPECT_NEAR(obs[53], -1.0f, 1e-6f);
  EXPECT_FLOAT_EQ(obs[54], 0.9f);
  EXPECT_FLOAT_EQ(obs[57], 0.6f);
}

TEST_F(ObservationTest, EstimatorLayoutIndices) {
  float in[kEstimatorInputSize + 1];
  in[kEstimatorInputSize] = 12345.0f;
  build_estimator_input(kGo1, s, c, ObservationContext{&last_action, &phase, &contact, nullptr, nullptr}, in);
  EXPECT_EQ(in[kEstimatorInputSize], 12345.0f);
  EXPECT_FLOAT_EQ(in[0], 0.1f);
  EXPECT_FLOAT_EQ(in[4], 2.0f);
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_NEAR(in[6 + j], 0.01f * static_cast<float>(j), 1e-6f);
    EXPECT_FLOAT_EQ(in[18 + j], -0.5f * static_cast<float>(j));
    EXPECT_FLOAT_EQ(in[30 + j], last_action[j]);
  }
  EXPECT_FLOAT_EQ(in[42], 1.5f);
  EXPECT_FLOAT_EQ(in[43], -0.3f);
  EXPECT_FLOAT_EQ(in[44], 0.25f);
  EXPECT_NEAR(in[46], 1.0f, 1e-6f);
  EXPECT_NEAR(in[48], -1.0f, 1e-6f);
  // Without a state estimator the odometry block is zero ...
  EXPECT_EQ(in[49], 0.0f);
  EXPECT_EQ(in[50], 0.0f);
  EXPECT_EQ(in[51], 0.0f);
  for (int j = 0; j < kNumJoints; ++j) EXPECT_EQ(in[EstimatorInputLayout::kJointError + j], 0.0f);
  // ... with one, its filtered velocity and window spread; with targets, q_des - q.
  JointVec q_des{};
  for (int j = 0; j < kNumJoints; ++j) q_des[j] = s.q_rad[j] + 0.02f * static_cast<float>(j) - 0.1f;
  StateEstimator est(kGo1, 0.0f);  // no filter: v_yaw is the last raw value
  Sensors st;
  st.q_rad = kGo1.default_q_rad;
  set_foot_says(st, 0, 0.4f);
  set_foot_says(st, 3, 0.6f);
  est.update(st, LegVec{1.0f, 0.0f, 0.0f, 1.0f}, 0.005f);
  build_estimator_input(kGo1, s, c, ObservationContext{&last_action, &phase, &contact, &est, &q_des}, in);
  EXPECT_FLOAT_EQ(in[EstimatorInputLayout::kOdometry], est.estimate().v_yaw_mps.x());
  EXPECT_FLOAT_EQ(in[EstimatorInputLayout::kOdometry + 1], est.estimate().v_yaw_mps.y());
  EXPECT_NEAR(in[EstimatorInputLayout::kOdometry], 0.5f, 1e-3f);
  EXPECT_FLOAT_EQ(in[EstimatorInputLayout::kFootSpread], est.window_spread());
  EXPECT_NEAR(in[EstimatorInputLayout::kFootSpread], 0.1f, 1e-3f);
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_NEAR(in[EstimatorInputLayout::kJointError + j], 0.02f * static_cast<float>(j) - 0.1f, 1e-6f);
  }
  EXPECT_STREQ(estimator_input_name(EstimatorInputLayout::kJointError + 11), "q_err_RR_calf");
}

TEST(ObservationNames, UniqueAndInLayoutOrder) {
  std::set<std::string> names;
  for (int i = 0; i < kPolicyObsSize; ++i) names.insert(policy_obs_name(i));
  EXPECT_EQ(names.size(), static_cast<size_t>(kPolicyObsSize));
  EXPECT_STREQ(policy_obs_name(PolicyObsLayout::kJointPos), "q_FL_hip");
  EXPECT_STREQ(policy_obs_name(PolicyObsLayout::kJointVel + 11), "qd_RR_calf");
  EXPECT_STREQ(policy_obs_name(PolicyObsLayout::kDesiredContact + 3), "contact_RR");
  EXPECT_STREQ(policy_obs_name(kPolicyObsSize), "");
  names.clear();
  for (int i = 0; i < kEstimatorInputSize; ++i) names.insert(estimator_input_name(i));
  EXPECT_EQ(names.size(), static_cast<size_t>(kEstimatorInputSize));
  EXPECT_STREQ(estimator_input_name(EstimatorInputLayout::kCommandVel), "cmd_vx");
  EXPECT_STREQ(estimator_input_name(EstimatorInputLayout::kPhaseSin), "phase_sin_FL");
  EXPECT_STREQ(estimator_input_name(EstimatorInputLayout::kFootSpread), "foot_spread");
}

}  // namespace
}  // namespace quadfx::fw
