// The reward's terms (reward_terms.hpp), each against a hand computation on a hand-made
// step record, and through reward_terms() at its place in reward.hpp's table.
#include <gtest/gtest.h>

#include <cmath>

#include "quadfx/fw/robot.hpp"
#include "quadfx/train/reward_terms.hpp"

namespace quadfx::train {
namespace {

const fw::RobotDescription& robot() { return fw::kGo1; }

// A record in which every term is 0 except the kernels, which are at their maximum 1
// (tracking exact, swing feet unloaded, stance feet still).
StepRecord still_record() {
  StepRecord r;
  r.nominal_base_height_m = 0.30f;
  r.base_height_m = 0.30f;
  r.periods = 4;
  r.policy_step = 5;
  return r;
}

// raw[k] of the record through the table, and the record's term function must agree.
double via_table(const StepRecord& r, int k, const RewardConfig& c = RewardConfig::quadfx()) {
  const StepReward s = reward_terms(r, c, robot());
  EXPECT_TRUE(s.finite);
  return s.terms.raw[static_cast<std::size_t>(k)];
}

TEST(Reward, StillRecordHasOnlyTheTrackingKernels) {
  const StepRecord r = still_record();
  const StepReward s = reward_terms(r, RewardConfig::quadfx(), robot());
  ASSERT_TRUE(s.finite);
  for (int k = 0; k < kNumRewardTerms; ++k) {
    const double want = (k == kRewPlanarVel || k == kRewYawRate || k == kRewHeading) ? 1.0 : 0.0;
    EXPECT_DOUBLE_EQ(s.terms.raw[static_cast<std::size_t>(k)], want) << kRewardTerms[static_cast<std::size_t>(k)].name;
  }
}

TEST(Reward, PlanarVelocityKernel) {
  StepRecord r = still_record();
  r.commands.vx_mps = 1.0f;
  r.commands.vy_mps = 0.2f;
  r.base_vel_yaw_mps = {0.5f, 0.0f, 0.3f};  // error (0.5, 0.2): e^2 = 0.29; vz plays no part
  RewardConfig c;
  c.sigma_vel = 0.25;
  const double want = std::exp(-0.29 / 0.25);  // 0.31349
  EXPECT_NEAR(reward::planar_velocity(r, c, robot()), want, 1e-6);
  EXPECT_NEAR(via_table(r, kRewPlanarVel, c), want, 1e-6);
}

TEST(Reward, YawRateKernel) {
  StepRecord r = still_record();
  r.commands.wz_rad_s = 0.5f;
  r.yaw_rate_rad_s = 0.4f;  // error 0.1, sigma 0.05: exp(-0.2)
  RewardConfig c;
  c.sigma_yaw = 0.05;
  EXPECT_NEAR(reward::yaw_rate(r, c, robot()), std::exp(-0.01 / 0.05), 1e-6);
  EXPECT_NEAR(via_table(r, kRewYawRate, c), 0.818731, 1e-6);
}

TEST(Reward, HeadingKernelOnTheHoldsError) {
  StepRecord r = still_record();
  r.heading_error_rad = -0.1f;  // 0.1 rad off, sigma 0.01 rad^2: exp(-1)
  r.yaw_rate_rad_s = 0.3f;      // the instantaneous rate plays no part
  RewardConfig c;
  c.sigma_heading = 0.01;
  EXPECT_NEAR(reward::heading(r, c, robot()), std::exp(-1.0), 1e-6);
  EXPECT_NEAR(via_table(r, kRewHeading, c), 0.367879, 1e-6);
  EXPECT_EQ(RewardConfig::quadfx().weight[kRewHeading], 0.0);  // not in Table 3: off unless asked for
}

TEST(Reward, ComHeightAgainstTheCommandedHeight) {
  StepRecord r = still_record();
  r.commands.com_height_offset_m = -0.05f;  // commanded 0.25 m
  r.base_height_m = 0.28f;                  // 0.03 m high: 9e-4
  EXPECT_NEAR(reward::com_height(r, {}, robot()), 9e-4, 1e-8);
  EXPECT_NEAR(via_table(r, kRewComHeight), 9e-4, 1e-8);
}

TEST(Reward, BodyPitchAgainstTheCommandedPitch) {
  StepRecord r = still_record();
  r.commands.pitch_rad = 0.1f;
  r.pitch_rad = -0.2f;  // 0.3 off: 0.09
  EXPECT_NEAR(reward::body_pitch(r, {}, robot()), 0.09, 1e-7);
  EXPECT_NEAR(via_table(r, kRewPitch), 0.09, 1e-7);
}

TEST(Reward, BodyRollIsTheSquaredRollAngle) {
  StepRecord r = still_record();
  r.roll_rad = -0.3f;
  r.pitch_rad = 0.2f;  // the pitch plays no part
  EXPECT_NEAR(reward::body_roll(r, {}, robot()), 0.09, 1e-7);
  EXPECT_NEAR(via_table(r, kRewRoll), 0.09, 1e-7);
}

TEST(Reward, SwingForceCountsLoadedSwingFeetOnly) {
  StepRecord r = still_record();
  r.desired_contact = {0.0f, 1.0f, 0.25f, 0.0f};
  r.foot_normal_force_n = {6.0f, 80.0f, 10.0f, 0.0f};
  r.foot_friction_force_n[0] = {8.0f, 0.0f, 0.0f};  // |F|^2 = 36 + 64 = 100
  r.foot_friction_force_n[1] = {30.0f, 0.0f, 0.0f};  // stance: C = 1, no cost
  RewardConfig c;
  c.sigma_force = 100.0;
  // foot 0: 1 * (1 - e^-1); foot 2: 0.75 * (1 - e^-1) (|F|^2 = 100); foot 3 unloaded: 0.
  const double want = 1.75 * (1.0 - std::exp(-1.0));  // 1.10620
  EXPECT_NEAR(reward::swing_force(r, c, robot()), want, 1e-6);
  EXPECT_NEAR(via_table(r, kRewSwingForce, c), want, 1e-6);
}

TEST(Reward, StanceVelocityCountsMovingStanceFeetOnly) {
  StepRecord r = still_record();
  r.desired_contact = {1.0f, 0.5f, 0.0f, 0.0f};
  r.foot_contact_vel_mps[0] = {1.0f, 2.0f, 2.0f};  // |v|^2 = 9
  r.foot_contact_vel_mps[1] = {1.0f, 0.0f, 0.0f};  // |v|^2 = 1, half stance
  r.foot_contact_vel_mps[2] = {5.0f, 0.0f, 0.0f};  // swing: no cost
  RewardConfig c;
  c.sigma_foot_vel = 10.0;
  const double want = (1.0 - std::exp(-0.9)) + 0.5 * (1.0 - std::exp(-0.1));  // 0.59343 + 0.04758
  EXPECT_NEAR(reward::stance_velocity(r, c, robot()), want, 1e-6);
  EXPECT_NEAR(via_table(r, kRewStanceVel, c), want, 1e-6);
}

TEST(Reward, PerPeriodSumsAreMeansOverThePeriods) {
  StepRecord r = still_record();
  r.periods = 4;
  r.airborne = 2.0;      // e.g. one foot at C = 1 in the air for two periods
  r.slip_sq = 0.5;
  r.collisions = 3.0;
  r.joint_limit = 1.0;
  r.torque_sq = 6.0;
  EXPECT_DOUBLE_EQ(reward::stance_airborne(r, {}, robot()), 0.5);
  EXPECT_DOUBLE_EQ(reward::foot_slip(r, {}, robot()), 0.125);
  EXPECT_DOUBLE_EQ(reward::collision(r, {}, robot()), 0.75);
  EXPECT_DOUBLE_EQ(reward::joint_limit(r, {}, robot()), 0.25);
  EXPECT_DOUBLE_EQ(reward::joint_torque(r, {}, robot()), 1.5);
  EXPECT_DOUBLE_EQ(via_table(r, kRewStanceAirborne), 0.5);
  EXPECT_DOUBLE_EQ(via_table(r, kRewFootSlip), 0.125);
  EXPECT_DOUBLE_EQ(via_table(r, kRewCollision), 0.75);
  EXPECT_DOUBLE_EQ(via_table(r, kRewJointLimit), 0.25);
  EXPECT_DOUBLE_EQ(via_table(r, kRewTorque), 1.5);
  r.periods = 0;  // nothing measured: no division by zero
  EXPECT_DOUBLE_EQ(reward::foot_slip(r, {}, robot()), 0.0);
}

TEST(Reward, TouchdownIsTheSumOfTheStepsTouchdowns) {
  StepRecord r = still_record();
  r.touchdown_m = 0.07;  // two touchdowns 0.03 and 0.04 m off
  EXPECT_DOUBLE_EQ(reward::touchdown_deviation(r, {}, robot()), 0.07);
  EXPECT_DOUBLE_EQ(via_table(r, kRewTouchdown), 0.07);
}

TEST(Reward, TouchdownTimingIsTheSumOfTheStepsLags) {
  StepRecord r = still_record();
  r.touchdown_lag = 3.5;  // touchdowns 20 ms early and 15 ms late, in units of 10 ms
  EXPECT_DOUBLE_EQ(reward::touchdown_timing(r, {}, robot()), 3.5);
  EXPECT_DOUBLE_EQ(via_table(r, kRewTouchdownTiming), 3.5);
}

TEST(Reward, BaseMotionTerms) {
  StepRecord r = still_record();
  r.base_vel_yaw_mps = {0.0f, 0.0f, -0.3f};
  r.base_omega_body_rad_s = {0.2f, -0.4f, 3.0f};  // yaw rate plays no part
  EXPECT_NEAR(reward::vertical_velocity(r, {}, robot()), 0.09, 1e-7);
  EXPECT_NEAR(reward::roll_pitch_rate(r, {}, robot()), 0.2, 1e-7);
  EXPECT_NEAR(via_table(r, kRewVerticalVel), 0.09, 1e-7);
  EXPECT_NEAR(via_table(r, kRewRollPitchRate), 0.2, 1e-7);
}

TEST(Reward, JointVelocityOverTheSpeedLimit) {
  StepRecord r = still_record();
  const float qd_max = robot().limits[1].qd_max_rad_s;  // thigh
  r.qd_rad_s[1] = 0.5f * qd_max;                        // (0.5)^2
  r.qd_rad_s[4] = -qd_max;                              // another thigh: 1
  EXPECT_NEAR(reward::joint_velocity(r, {}, robot()), 1.25, 1e-6);
  EXPECT_NEAR(via_table(r, kRewJointVel), 1.25, 1e-6);
}

TEST(Reward, JointAccelerationOverThePolicyStep) {
  StepRecord r = still_record();
  r.qd_prev_rad_s[0] = 1.0f;
  r.qd_rad_s[0] = 1.2f;  // 0.2 rad/s in 0.02 s: 10 rad/s^2, squared 100
  r.qd_prev_rad_s[7] = -0.1f;
  r.qd_rad_s[7] = 0.1f;  // 0.2 / 0.02 again
  EXPECT_NEAR(reward::joint_acceleration(r, {}, robot()), 200.0, 1e-2);
  EXPECT_NEAR(via_table(r, kRewJointAcc), 200.0, 1e-2);
}

TEST(Reward, ActionRateAndSmoothnessNeedTheirHistory) {
  StepRecord r = still_record();
  r.action[2] = 1.0f;
  r.action_prev1[2] = 0.5f;
  r.action_prev2[2] = 0.5f;
  // rate: (0.5 - 1)^2 = 0.25; second difference: 0.5 - 1 + 1 = 0.5, squared 0.25
  r.action[5] = -1.0f;  // rate 1, second difference (0 - 0 - 1)^2 = 1
  r.policy_step = 2;
  EXPECT_NEAR(reward::action_rate(r, {}, robot()), 1.25, 1e-7);
  EXPECT_NEAR(reward::action_smoothness_2(r, {}, robot()), 1.25, 1e-7);
  EXPECT_NEAR(via_table(r, kRewActionRate), 1.25, 1e-7);
  EXPECT_NEAR(via_table(r, kRewActionSmooth2), 1.25, 1e-7);
  r.policy_step = 1;  // the action two steps back is from another episode
  EXPECT_NEAR(reward::action_rate(r, {}, robot()), 1.25, 1e-7);
  EXPECT_DOUBLE_EQ(reward::action_smoothness_2(r, {}, robot()), 0.0);
  r.policy_step = 0;
  EXPECT_DOUBLE_EQ(reward::action_rate(r, {}, robot()), 0.0);
}

TEST(Reward, FallIsOneOnTheFallingStep) {
  StepRecord r = still_record();
  EXPECT_DOUBLE_EQ(reward::fall(r, {}, robot()), 0.0);
  r.fallen = true;
  EXPECT_DOUBLE_EQ(reward::fall(r, {}, robot()), 1.0);
  EXPECT_DOUBLE_EQ(via_table(r, kRewFall), 1.0);
}

// The weighted sum: walking on target earns the two tracking weights; a penalty enters with
// its (negative) weight.
TEST(Reward, TotalIsTheWeightedSum) {
  StepRecord r = still_record();
  RewardConfig c = RewardConfig::quadfx();
  EXPECT_NEAR(reward_terms(r, c, robot()).terms.total(c), c.weight[kRewPlanarVel] + c.weight[kRewYawRate], 1e-12);
  r.fallen = true;
  c.weight[kRewFall] = -20.0;
  EXPECT_NEAR(reward_terms(r, c, robot()).terms.total(c), c.weight[kRewPlanarVel] + c.weight[kRewYawRate] - 20.0,
              1e-12);
}

TEST(Reward, NonFiniteMeasurementZeroesEveryTerm) {
  StepRecord r = still_record();
  r.base_height_m = std::nanf("");
  const StepReward s = reward_terms(r, RewardConfig::quadfx(), robot());
  EXPECT_FALSE(s.finite);
  for (double x : s.terms.raw) EXPECT_EQ(x, 0.0);
}

}  // namespace
}  // namespace quadfx::train
