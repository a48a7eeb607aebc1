// The paper's Table 3 reward, term by term, per policy step (50 Hz).
//
// Each term is a raw value x_k >= 0 (a "kernel" such as exp(-e^2/sigma), or a squared norm, or
// a count) multiplied by its weight w_k; the step reward is sum_k w_k x_k. The paper prints
// the weights per policy step (walk-these-ways scales times dt = 0.02). How every sign is read
// is written next to the term and in host_sim/train/README.md:
//  - planar velocity / yaw rate: exp(-e^2 / sigma), positive weight: reward for tracking.
//  - swing force / stance velocity: printed as exp(-x^2/sigma) with a negative weight, which
//    would PAY for large swing forces. Read as walk-these-ways does: the penalty kernel is
//    (1 - exp(-x^2 / sigma)), zero when the swing foot is unloaded / the stance foot is still.
//  - every other term is a non-negative quantity with a negative weight: a penalty.
//  - joint torque and joint velocity: with tau in N m and qd in rad/s a weight of -9e-3 on
//    ||tau||^2 would be about -2 per step while walking, a hundred times the tracking terms.
//    Here they are taken over the joint's limits (tau / tau_max, qd / qd_max); see the README.
#pragma once

#include <array>
#include <cstddef>

namespace quadfx::train {

enum class RewardGroup { Tracking, GaitExecution, Stability, Constraints };

enum RewardTerm : int {
  kRewPlanarVel = 0,
  kRewYawRate,
  kRewComHeight,
  kRewPitch,
  kRewSwingForce,
  kRewStanceVel,
  kRewStanceAirborne,
  kRewTouchdown,
  kRewVerticalVel,
  kRewRollPitchRate,
  kRewFootSlip,
  kRewCollision,
  kRewJointLimit,
  kRewTorque,
  kRewJointVel,
  kRewJointAcc,
  kRewActionRate,
  kRewActionSmooth2,
  kRewFall,
  kRewHeading,
  kRewSwingHeight,
  kRewTouchdownTiming,
  kRewRoll,
  kNumRewardTerms
};

struct RewardTermInfo {
  const char* name;
  RewardGroup group;
  double paper_weight;  // Table 3, as printed
};

/// Table 3, in RewardTerm order. The Figure 4 grouping: kinematic tracking (velocity, yaw,
/// CoM height, pitch), gait execution (swing force, stance velocity, touchdown deviation),
/// motion stability (vertical velocity, roll/pitch rate, foot slip), motion constraints.
inline constexpr std::array<RewardTermInfo, kNumRewardTerms> kRewardTerms{{
    // name, Figure 4 group, Table 3 weight
    {"planar_velocity", RewardGroup::Tracking, 0.02},
    {"yaw_rate", RewardGroup::Tracking, 0.01},
    {"com_height", RewardGroup::Tracking, -0.08},
    {"body_pitch", RewardGroup::Tracking, -0.10},
    {"swing_force", RewardGroup::GaitExecution, -0.08},
    {"stance_velocity", RewardGroup::GaitExecution, -0.08},
    // Not in Table 3 (weight 0 there): the share of the schedule's stance a foot spends in the
    // air, sum_f C_f [F_f <= contact_force_n]. With walk-these-ways' kernels a loaded swing foot
    // costs the full swing-force weight at ~10 N while a foot still in the air at stance costs
    // 1 - exp(-|v|^2 / 10), ~0.2 at 1.5 m/s: the policy lands late and lifts off early
    // (host_sim/train/README.md). quadfx-train policy --stance-airborne-weight sets it.
    {"stance_airborne", RewardGroup::GaitExecution, 0.0},
    {"touchdown_deviation", RewardGroup::GaitExecution, -0.10},
    {"vertical_velocity", RewardGroup::Stability, -4e-4},
    {"roll_pitch_rate", RewardGroup::Stability, -2e-5},
    {"foot_slip", RewardGroup::Stability, -8e-4},
    {"collision", RewardGroup::Constraints, -0.02},
    {"joint_limit", RewardGroup::Constraints, -0.20},
    {"joint_torque", RewardGroup::Constraints, -9e-3},
    {"joint_velocity", RewardGroup::Constraints, -9e-3},
    {"joint_acceleration", RewardGroup::Constraints, -5e-9},
    {"action_rate", RewardGroup::Constraints, -2e-3},
    {"action_smoothness_2", RewardGroup::Constraints, -2e-3},
    // Not in Table 3 (weight 0 there): 1 on the policy step the robot falls (the episode ends).
    // The step reward is negative on average (tracking +0.18, the penalties about -0.2 per step
    // for a policy trained without it), so without it an episode that ends early costs less than one
    // that walks on: on ice, where the tracking term pays little, falling is what PPO is paid
    // for. quadfx-train policy --fall-penalty sets it (regenerate-weights.sh: 20 in the
    // slippery-trot stages).
    {"fall", RewardGroup::Stability, 0.0},
    // Not in Table 3 (weight 0 there): exp(-e_psi^2 / sigma_heading), e_psi the heading error
    // PolicyCore keeps (the commanded yaw rate integrated against the gyro's, the board's own
    // estimate). The yaw-rate kernel reads the instantaneous rate, which a trot swings by
    // +-0.3 - 0.5 rad/s about its mean every step, so a small steady bias (2 deg/s) is nearly
    // free there; the heading error integrates it away from the swing. quadfx-train policy
    // --reward-weight heading=W sets it.
    {"heading", RewardGroup::Tracking, 0.0},
    // Not in Table 3 (weight 0 there): the swing foot's height against the commanded swing
    // height, sum_f (1 - C_f) (z_f - h_swing (1 - cos 2 pi s) / 2)^2 over the control periods,
    // s the swing's progress (walk-these-ways' foot clearance). Nothing else in the reward
    // looks at the swing height a command asks for, and a foot that stays down through a
    // whole swing costs only the saturated swing-force kernel: at 4 Hz the policy skips
    // swings. quadfx-train policy --reward-weight swing_height=W sets it.
    {"swing_height", RewardGroup::GaitExecution, 0.0},
    // Not in Table 3 (weight 0 there): how far each touchdown of the step is from the
    // schedule's, |t - t_sched| in units of 10 ms, capped at 5 (50 ms), summed over the step's
    // touchdowns (t_sched where the foot's phase wraps to 0, C_f = 1/2). The stance-airborne
    // and swing-force terms read the smooth schedule, whose ramp is s / f wide (41 ms at 2 Hz):
    // a foot that lands 40 ms late or early costs them little, and a trot learned that way
    // lands its front pair early and its rear pair late. quadfx-train policy --reward-weight
    // touchdown_timing=W sets it.
    {"touchdown_timing", RewardGroup::GaitExecution, 0.0},
    // Not in Table 3 (weight 0 there): roll^2, the body's roll angle. Table 3 holds the pitch
    // to its command but the roll only through the roll/pitch rate at -2e-5, which costs
    // nothing: a trot trained on it rolls +-0.3 - 0.45 rad every cycle (trot 1.0 m/s 2 Hz,
    // mu 1.0). quadfx-train policy --reward-weight body_roll=W sets it.
    {"body_roll", RewardGroup::Tracking, 0.0},
}};

inline const char* reward_group_name(RewardGroup g) {
  switch (g) {
    case RewardGroup::Tracking: return "kinematic_tracking";
    case RewardGroup::GaitExecution: return "gait_execution";
    case RewardGroup::Stability: return "motion_stability";
    case RewardGroup::Constraints: return "motion_constraints";
  }
  return "";
}

struct RewardConfig {
  std::array<double, kNumRewardTerms> weight{};  // per policy step
  double sigma_vel = 0.25;         // (m/s)^2, walk-these-ways tracking_sigma
  // (rad/s)^2. Not 0.25 as for the velocity: with 0.25 a 0.11 rad/s yaw-rate error costs 5% of
  // the term and the policy settled at 0.39 rad/s for a 0.5 command (the reference gait alone
  // tracks 0.50); 0.05 makes the same error cost 21%.
  double sigma_yaw = 0.05;
  double sigma_heading = 0.01;     // rad^2: a 0.1 rad (5.7 deg) heading error keeps exp(-1) of the term
  double sigma_force = 100.0;      // N^2, walk-these-ways gait_force_sigma
  double sigma_foot_vel = 10.0;    // (m/s)^2, walk-these-ways gait_vel_sigma
  double contact_force_n = 1.0;    // measured contact: normal force above this (as the metrics, quadfx/sim/metrics.hpp)

  /// Table 3 weights as printed.
  static RewardConfig paper() {
    RewardConfig c;
    for (int k = 0; k < kNumRewardTerms; ++k) c.weight[k] = kRewardTerms[k].paper_weight;
    return c;
  }
  /// What quadfx trains with: Table 3 with the two tracking rewards scaled by
  /// `tracking_scale` (README: with the printed 0.02 / 0.01 the reference gait earns about
  /// -0.03 per step, so an early fall would pay; x10 makes walking worth +0.18 per step).
  static RewardConfig quadfx(double tracking_scale = 10.0) {
    RewardConfig c = paper();
    c.weight[kRewPlanarVel] *= tracking_scale;
    c.weight[kRewYawRate] *= tracking_scale;
    return c;
  }
};

/// Raw term values of one policy step, and their weighted sum.
struct RewardTerms {
  std::array<double, kNumRewardTerms> raw{};
  double total(const RewardConfig& c) const {
    double r = 0.0;
    for (int k = 0; k < kNumRewardTerms; ++k) r += c.weight[k] * raw[k];
    return r;
  }
};

}  // namespace quadfx::train
