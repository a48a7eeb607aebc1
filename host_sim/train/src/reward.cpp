// The reward's terms (reward_terms.hpp): one pure function of a StepRecord each.
#include "quadfx/train/reward_terms.hpp"

#include <cmath>

namespace quadfx::train {

namespace {

double sq(double x) { return x * x; }

/// A per-period sum as a mean over the step's periods (0 for a record without periods).
double per_period(double sum, const StepRecord& r) { return r.periods > 0 ? sum / r.periods : 0.0; }

const fw::JointLimits& limits(const fw::RobotDescription& robot, int joint) {
  return robot.limits[static_cast<std::size_t>(joint % fw::kJointsPerLeg)];
}

}  // namespace

namespace reward {

double planar_velocity(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription&) {
  const double e2 = sq(r.base_vel_yaw_mps[0] - r.commands.vx_mps) + sq(r.base_vel_yaw_mps[1] - r.commands.vy_mps);
  return std::exp(-e2 / c.sigma_vel);
}

double yaw_rate(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription&) {
  return std::exp(-sq(r.yaw_rate_rad_s - r.commands.wz_rad_s) / c.sigma_yaw);
}

double heading(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription&) {
  return std::exp(-sq(r.heading_error_rad) / c.sigma_heading);
}

double com_height(const StepRecord& r, const RewardConfig&, const fw::RobotDescription&) {
  const float h_cmd = r.nominal_base_height_m + r.commands.com_height_offset_m;
  return sq(r.base_height_m - h_cmd);
}

double body_pitch(const StepRecord& r, const RewardConfig&, const fw::RobotDescription&) {
  return sq(r.pitch_rad - r.commands.pitch_rad);
}

double body_roll(const StepRecord& r, const RewardConfig&, const fw::RobotDescription&) { return sq(r.roll_rad); }

double swing_force(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription&) {
  double sum = 0.0;
  for (int f = 0; f < fw::kNumLegs; ++f) {
    const Vec3f& t = r.foot_friction_force_n[static_cast<std::size_t>(f)];
    const double f2 = sq(r.foot_normal_force_n[static_cast<std::size_t>(f)]) + sq(t[0]) + sq(t[1]) + sq(t[2]);
    sum += (1.0 - r.desired_contact[static_cast<std::size_t>(f)]) * (1.0 - std::exp(-f2 / c.sigma_force));
  }
  return sum;
}

double stance_velocity(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription&) {
  double sum = 0.0;
  for (int f = 0; f < fw::kNumLegs; ++f) {
    const Vec3f& v = r.foot_contact_vel_mps[static_cast<std::size_t>(f)];
    const double v2 = sq(v[0]) + sq(v[1]) + sq(v[2]);
    sum += r.desired_contact[static_cast<std::size_t>(f)] * (1.0 - std::exp(-v2 / c.sigma_foot_vel));
  }
  return sum;
}

double stance_airborne(const StepRecord& r, const RewardConfig&, const fw::RobotDescription&) {
  return per_period(r.airborne, r);
}

double swing_height(const StepRecord& r, const RewardConfig&, const fw::RobotDescription&) {
  return per_period(r.swing_height_sq, r);
}

double touchdown_deviation(const StepRecord& r, const RewardConfig&, const fw::RobotDescription&) {
  return r.touchdown_m;
}

double touchdown_timing(const StepRecord& r, const RewardConfig&, const fw::RobotDescription&) {
  return r.touchdown_lag;
}

double vertical_velocity(const StepRecord& r, const RewardConfig&, const fw::RobotDescription&) {
  return sq(r.base_vel_yaw_mps[2]);
}

double roll_pitch_rate(const StepRecord& r, const RewardConfig&, const fw::RobotDescription&) {
  return sq(r.base_omega_body_rad_s[0]) + sq(r.base_omega_body_rad_s[1]);
}

double foot_slip(const StepRecord& r, const RewardConfig&, const fw::RobotDescription&) {
  return per_period(r.slip_sq, r);
}

double collision(const StepRecord& r, const RewardConfig&, const fw::RobotDescription&) {
  return per_period(r.collisions, r);
}

double joint_limit(const StepRecord& r, const RewardConfig&, const fw::RobotDescription&) {
  return per_period(r.joint_limit, r);
}

double joint_torque(const StepRecord& r, const RewardConfig&, const fw::RobotDescription&) {
  return per_period(r.torque_sq, r);
}

double joint_velocity(const StepRecord& r, const RewardConfig&, const fw::RobotDescription& robot) {
  double sum = 0.0;
  for (int j = 0; j < fw::kNumJoints; ++j) sum += sq(r.qd_rad_s[static_cast<std::size_t>(j)] / limits(robot, j).qd_max_rad_s);
  return sum;
}

double joint_acceleration(const StepRecord& r, const RewardConfig&, const fw::RobotDescription&) {
  // legged_gym / walk-these-ways: the acceleration over the policy step, (qd - qd_prev) / dt.
  double sum = 0.0;
  for (std::size_t j = 0; j < static_cast<std::size_t>(fw::kNumJoints); ++j) {
    sum += sq((r.qd_rad_s[j] - r.qd_prev_rad_s[j]) / fw::Rates::kPolicyDt);
  }
  return sum;
}

double action_rate(const StepRecord& r, const RewardConfig&, const fw::RobotDescription&) {
  if (r.policy_step < 1) return 0.0;  // no previous action in this episode
  double sum = 0.0;
  for (std::size_t j = 0; j < static_cast<std::size_t>(fw::kNumJoints); ++j) sum += sq(r.action_prev1[j] - r.action[j]);
  return sum;
}

double action_smoothness_2(const StepRecord& r, const RewardConfig&, const fw::RobotDescription&) {
  if (r.policy_step < 2) return 0.0;
  double sum = 0.0;
  for (std::size_t j = 0; j < static_cast<std::size_t>(fw::kNumJoints); ++j) {
    sum += sq(r.action_prev2[j] - 2.0f * r.action_prev1[j] + r.action[j]);
  }
  return sum;
}

double fall(const StepRecord& r, const RewardConfig&, const fw::RobotDescription&) { return r.fallen ? 1.0 : 0.0; }

}  // namespace reward

const std::array<RewardTermFn, kNumRewardTerms> kRewardTermFns{{
    reward::planar_velocity,     reward::yaw_rate,       reward::com_height,      reward::body_pitch,
    reward::swing_force,         reward::stance_velocity, reward::stance_airborne, reward::touchdown_deviation,
    reward::vertical_velocity,   reward::roll_pitch_rate, reward::foot_slip,       reward::collision,
    reward::joint_limit,         reward::joint_torque,   reward::joint_velocity,  reward::joint_acceleration,
    reward::action_rate,         reward::action_smoothness_2, reward::fall,    reward::heading,
    reward::swing_height,        reward::touchdown_timing, reward::body_roll,
}};

StepReward reward_terms(const StepRecord& r, const RewardConfig& c, const fw::RobotDescription& robot) {
  StepReward out;
  for (std::size_t k = 0; k < kRewardTermFns.size(); ++k) {
    out.terms.raw[k] = kRewardTermFns[k](r, c, robot);
    out.finite = out.finite && std::isfinite(out.terms.raw[k]);
  }
  if (!out.finite) out.terms.raw.fill(0.0);
  return out;
}

}  // namespace quadfx::train
