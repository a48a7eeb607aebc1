#include "quadfx/fw/policy_core.hpp"

#include <cmath>

namespace quadfx::fw {

PolicyCore::PolicyCore(const RobotDescription& robot, const PolicyConfig& config) noexcept
    : robot_(&robot), config_(config), reference_(robot, config.reference) {
  reset();
}

void PolicyCore::reset() noexcept {
  reference_.reset();
  last_action_.fill(0.0f);
  q_des_ = robot_->default_q_rad;
  substeps_ = 0;
  shaped_v_ = Vec2f{0.0f, 0.0f};
  heading_error_ = 0.0f;
  held_wz_ = 0.0f;
  telemetry_ = Telemetry{};
}

Commands PolicyCore::shaped(const Commands& commands) const noexcept {
  Commands c = commands;
  if (config_.command_accel_mps2 > 0.0f) {
    c.vx_mps = shaped_v_.x;
    c.vy_mps = shaped_v_.y;
  }
  if (config_.heading_gain > 0.0f) c.wz_rad_s = held_wz_;
  return c;
}

void PolicyCore::estimator_input(const Sensors& sensors, const Commands& commands,
                                 float input[kEstimatorInputSize]) const noexcept {
  const ObservationContext ctx{&last_action_, &reference_.clock().foot_phase(),
                               &reference_.desired_contact(), &reference_.state_estimator(), &q_des_};
  build_estimator_input(*robot_, sensors, shaped(commands), ctx, input);
}

void PolicyCore::prepare(const Sensors& sensors, const Commands& raw,
                         float obs[kPolicyObsSize]) noexcept {
  // Velocity command shaping, once per policy period. A non-finite command leaves the shaped
  // one where it was (on the board the Supervisor has already replaced it).
  if (config_.command_accel_mps2 > 0.0f) {
    const float dv = config_.command_accel_mps2 * Rates::kPolicyDt;
    auto follow = [dv](float& v, float target) noexcept {
      if (!std::isfinite(target)) return;
      const float e = target - v;
      v = e > dv ? v + dv : (e < -dv ? v - dv : target);
    };
    follow(shaped_v_.x, raw.vx_mps);
    follow(shaped_v_.y, raw.vy_mps);
  }
  {
    // Heading error: the commanded yaw rate integrated against the measured one (world z in
    // the base frame is -g for the unit projected gravity g). Kept with the hold off too (the
    // trainer's heading reward reads it); it changes the command only with heading_gain > 0.
    const auto& g = sensors.projected_gravity;
    const auto& w = sensors.omega_body_rad_s;
    const float g_norm = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    const float yaw_rate = g_norm > 0.5f ? -(w[0] * g[0] + w[1] * g[1] + w[2] * g[2]) / g_norm : w[2];
    const float wz_cmd = std::isfinite(raw.wz_rad_s) ? raw.wz_rad_s : 0.0f;
    if (std::isfinite(yaw_rate)) {
      const float lim = config_.heading_error_max_rad;
      float e = heading_error_ + (wz_cmd - yaw_rate) * Rates::kPolicyDt;
      e = e > lim ? lim : (e < -lim ? -lim : e);
      heading_error_ = e;
    }
    if (config_.heading_gain > 0.0f) {
      const float wmax = config_.heading_wz_max_rad_s;
      float wz = wz_cmd + config_.heading_gain * heading_error_;
      held_wz_ = wz > wmax ? wmax : (wz < -wmax ? -wmax : wz);
    }
  }
  const Commands commands = shaped(raw);
  // One policy period in all: whatever control_step() already advanced, the rest here (so a
  // caller that never calls control_step() gets the 50 Hz behaviour whatever the flag says).
  float dt = Rates::kPolicyDt - static_cast<float>(substeps_) * Rates::kControlDt;
  if (dt < Rates::kControlDt) dt = Rates::kControlDt;
  substeps_ = 0;
  // The estimator input of the next policy step averages the foot spread from here on (it
  // is built before prepare(): see estimator_input()).
  reference_.restart_spread_window();
  reference_.update(sensors, commands, dt);
  const ObservationContext ctx{&last_action_, &reference_.clock().foot_phase(),
                               &reference_.desired_contact(), nullptr, nullptr};
  build_policy_observation(*robot_, sensors, commands, ctx, obs);
  telemetry_.foot_phase = reference_.clock().foot_phase();
  telemetry_.desired_contact = reference_.desired_contact();
  telemetry_.com_height_offset_m = commands.com_height_offset_m;
  ++telemetry_.policy_steps;
}

void PolicyCore::apply(const float action[kActionSize], Actuation& out) noexcept {
  const float clip = config_.action_clip;
  for (unsigned j = 0; j < static_cast<unsigned>(kNumJoints); ++j) {
    const float a = action[j];
    // Inside the clip range (NaN fails both comparisons) the action is kept as it is; the
    // rest, rare, is clipped, and a non-finite action counts as zero.
    if (a >= -clip && a <= clip) {
      last_action_[j] = a;
    } else {
      last_action_[j] = !std::isfinite(a) ? 0.0f : (a < -clip ? -clip : clip);
    }
  }
  compose(out);
}

void PolicyCore::control_step(const Sensors& sensors, const Commands& commands,
                              Actuation& out) noexcept {
  reference_.update(sensors, shaped(commands), Rates::kControlDt);
  ++substeps_;
  telemetry_.foot_phase = reference_.clock().foot_phase();
  telemetry_.desired_contact = reference_.desired_contact();
  compose(out);
}

void PolicyCore::compose(Actuation& out) noexcept {
  reference_.actuation(out);
  for (unsigned j = 0; j < static_cast<unsigned>(kNumJoints); ++j) {
    const auto& lim = robot_->limits[j % static_cast<unsigned>(kJointsPerLeg)];
    float q = reference_.q_ref()[j] + config_.action_scale_rad * last_action_[j];
    q = q < lim.q_min_rad ? lim.q_min_rad : (q > lim.q_max_rad ? lim.q_max_rad : q);
    q_des_[j] = q;
  }
  out.q_des_rad = q_des_;
}

}  // namespace quadfx::fw
