// The policy observation and the estimator input: one builder for the trainer and the firmware,
// so that training and deployment cannot drift apart. Values are raw (SI units, not
// normalised); the model spec's input normalisation is applied by the network wrapper.
//
// Policy observation, kPolicyObsSize = 58 floats:
//   [0..2]   projected gravity (base frame, unit)   [3..5]   omega body, rad/s
//   [6..8]   commanded vx, vy (m/s), wz (rad/s)       [9]      gait frequency, Hz
//   [10]     duty                                      [11]     CoM height offset, m
//   [12]     swing height, m                           [13]     commanded pitch, rad
//   [14..25] q - q_default, rad                        [26..37] qd, rad/s
//   [38..49] last action (clipped, unscaled)           [50..53] sin(2 pi phi_i), FL FR RL RR
//   [54..57] desired contact C_i in [0, 1]
// Estimator input (proprioception + commands + phase), kEstimatorInputSize = 64 floats:
//   [0..2] projected gravity  [3..5] omega  [6..17] q - q_default  [18..29] qd
//   [30..41] last action  [42..44] commanded vx, vy, wz  [45..48] sin(2 pi phi_i)
//   [49..50] leg-odometry velocity vx, vy (yaw-aligned, filtered; state_estimator.hpp), m/s
//   [51]     foot spread, mean over the control ticks since the last policy step, m/s
//   [52..63] q_des - q: position error of the applied joint targets, rad (the PD's share of
//            the joint torques: how hard the legs push, which a slippery floor limits)
#pragma once

#include "quadfx/fw/state_estimator.hpp"
#include "quadfx/fw/types.hpp"

namespace quadfx::fw {

inline constexpr int kPolicyObsSize = 58;
inline constexpr int kEstimatorInputSize = 64;
inline constexpr int kActionSize = kNumJoints;

/// Offsets of each block in the policy observation.
struct PolicyObsLayout {
  static constexpr int kGravity = 0;
  static constexpr int kOmega = 3;
  static constexpr int kCommandVel = 6;
  static constexpr int kFreq = 9;
  static constexpr int kDuty = 10;
  static constexpr int kComHeightOffset = 11;
  static constexpr int kSwingHeight = 12;
  static constexpr int kPitch = 13;
  static constexpr int kJointPos = 14;
  static constexpr int kJointVel = 26;
  static constexpr int kLastAction = 38;
  static constexpr int kPhaseSin = 50;
  static constexpr int kDesiredContact = 54;
  static constexpr int kSize = 58;
};
static_assert(PolicyObsLayout::kSize == kPolicyObsSize, "policy observation layout");

/// Offsets of each block in the estimator input.
struct EstimatorInputLayout {
  static constexpr int kGravity = 0;
  static constexpr int kOmega = 3;
  static constexpr int kJointPos = 6;
  static constexpr int kJointVel = 18;
  static constexpr int kLastAction = 30;
  static constexpr int kCommandVel = 42;
  static constexpr int kPhaseSin = 45;
  static constexpr int kOdometry = 49;
  static constexpr int kFootSpread = 51;
  static constexpr int kJointError = 52;
  static constexpr int kSize = 64;
};
static_assert(EstimatorInputLayout::kSize == kEstimatorInputSize, "estimator input layout");

/// Everything an observation is built from besides Sensors and Commands.
struct ObservationContext {
  const JointVec* last_action;      // clipped, unscaled
  const LegVec* foot_phase;         // phi_i in [0, 1)
  const LegVec* desired_contact;    // C_i in [0, 1] (unused by the estimator input)
  /// Leg odometry (estimator input only; nullptr writes zeros there).
  const StateEstimator* state;
  /// Joint targets being applied (estimator input only; nullptr writes zeros).
  const JointVec* q_des;
};

void build_policy_observation(const RobotDescription& robot, const Sensors& sensors,
                              const Commands& commands, const ObservationContext& ctx,
                              float obs[kPolicyObsSize]) noexcept;

void build_estimator_input(const RobotDescription& robot, const Sensors& sensors,
                           const Commands& commands, const ObservationContext& ctx,
                           float input[kEstimatorInputSize]) noexcept;

/// Short names of each element ("gravity_x", "q_FL_hip", "phase_sin_RR", ...), for model
/// specs, calibration sets and logs. Out-of-range i gives "".
const char* policy_obs_name(int i) noexcept;
const char* estimator_input_name(int i) noexcept;

}  // namespace quadfx::fw
