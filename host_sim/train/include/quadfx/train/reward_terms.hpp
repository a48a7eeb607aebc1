// The reward's terms as pure functions of a step record (what one policy step measured).
//
// The environment measures (locomotion_env.cpp: one StepRecord per policy step, summed over
// its Rates::kDecimation control periods where a term is a per-period quantity); the terms
// here turn a record into the raw values x_k of reward.hpp's table, and the step reward is
// sum_k w_k x_k (RewardTerms::total). Each term reads nothing but its arguments, so each is
// tested against a hand computation (tests/train/test_reward.cpp).
#pragma once

#include <array>

#include "quadfx/fw/robot.hpp"
#include "quadfx/fw/types.hpp"
#include "quadfx/train/reward.hpp"

namespace quadfx::train {

using Vec3f = std::array<float, 3>;

/// What one policy step measured.
struct StepRecord {
  // ---- the step's commands and schedule
  fw::Commands commands{};           // as the controller ran them (after the supervisor's clamps)
  float nominal_base_height_m = 0.0f;  // the robot's base height at CoM offset 0
  fw::LegVec desired_contact{};        // C_f of the contact schedule at the policy step
  int policy_step = 0;                 // policy steps of the episode before this one

  // ---- summed over the step's control periods
  int periods = 0;                 // control periods measured (Rates::kDecimation)
  double slip_sq = 0.0;            // |v_xy|^2 of the contact point, over (period, foot in contact)
  double touchdown_m = 0.0;        // |foot - commanded foothold|, over the touchdowns of the step
  double touchdown_lag = 0.0;      // min(|t - t_sched| / 10 ms, 5), over the touchdowns of the step
  double airborne = 0.0;           // C_f over (period, foot out of contact)
  double swing_height_sq = 0.0;    // (1 - C_f) (z_f - z_target_f)^2, over (period, foot): reward.hpp
  double collisions = 0.0;         // thigh and calf ground contacts, over periods
  double joint_limit = 0.0;        // joints beyond the soft limits, over periods
  double torque_sq = 0.0;          // (tau / tau_max)^2, over (period, joint)
  bool fallen = false;             // in any period

  // ---- at the end of the step
  Vec3f base_vel_yaw_mps{};        // base velocity, yaw-aligned frame
  float yaw_rate_rad_s = 0.0f;     // about the vertical
  float heading_error_rad = 0.0f;  // the heading hold's psi_ref - psi (0 with the hold off)
  Vec3f base_omega_body_rad_s{};   // body frame (roll, pitch, yaw rates)
  float base_height_m = 0.0f;
  float pitch_rad = 0.0f;
  float roll_rad = 0.0f;
  fw::LegVec foot_normal_force_n{};
  std::array<Vec3f, fw::kNumLegs> foot_friction_force_n{};
  std::array<Vec3f, fw::kNumLegs> foot_contact_vel_mps{};
  fw::JointVec qd_rad_s{};
  fw::JointVec qd_prev_rad_s{};    // at the end of the previous policy step
  fw::JointVec action{};           // the clipped action the controller applied (last_action)
  fw::JointVec action_prev1{};     // one and two policy steps before
  fw::JointVec action_prev2{};
};

/// One term: raw value x_k of a record (reward.hpp says how each sign is read).
using RewardTermFn = double (*)(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);

namespace reward {
double planar_velocity(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double yaw_rate(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double heading(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double swing_height(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double com_height(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double body_pitch(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double swing_force(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double stance_velocity(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double stance_airborne(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double touchdown_timing(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double body_roll(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double touchdown_deviation(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double vertical_velocity(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double roll_pitch_rate(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double foot_slip(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double collision(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double joint_limit(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double joint_torque(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double joint_velocity(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double joint_acceleration(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double action_rate(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double action_smoothness_2(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
double fall(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);
}  // namespace reward

/// The term functions in RewardTerm order (kRewardTerms' names).
extern const std::array<RewardTermFn, kNumRewardTerms> kRewardTermFns;

/// Every raw term of a record. A non-finite term (a physics blow-up) zeroes them all and sets
/// `finite` false: the environment ends such an episode.
struct StepReward {
  RewardTerms terms{};
  bool finite = true;
};
StepReward reward_terms(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot);

}  // namespace quadfx::train
