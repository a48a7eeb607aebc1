#include "quadfx/app/safety.hpp"

#include <cmath>

namespace quadfx::app {

namespace {

bool finite(float x) noexcept { return std::isfinite(x); }

template <std::size_t N>
bool all_finite(const std::array<float, N>& v) noexcept {
  for (float x : v)
    if (!finite(x)) return false;
  return true;
}

/// Clamps x to [lo, hi]; returns true when it had to.
bool clamp_to(float& x, float lo, float hi) noexcept {
  if (x < lo) {
    x = lo;
    return true;
  }
  if (x > hi) {
    x = hi;
    return true;
  }
  return false;
}

}  // namespace

SensorCheck Supervisor::check_sensors(const fw::Sensors& s) const noexcept {
  if (!all_finite(s.projected_gravity) || !all_finite(s.omega_body_rad_s) || !all_finite(s.q_rad) ||
      !all_finite(s.qd_rad_s))
    return SensorCheck::NotFinite;
  const auto& g = s.projected_gravity;
  const float norm = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  if (std::fabs(norm - 1.0f) > config_.gravity_norm_tolerance) return SensorCheck::OutOfRange;
  for (float w : s.omega_body_rad_s)
    if (std::fabs(w) > config_.omega_max_rad_s) return SensorCheck::OutOfRange;
  for (int j = 0; j < fw::kNumJoints; ++j) {
    const fw::JointLimits& lim = robot_->limits[static_cast<unsigned>(j % fw::kJointsPerLeg)];
    const float q = s.q_rad[static_cast<unsigned>(j)];
    if (q < lim.q_min_rad - config_.q_margin_rad || q > lim.q_max_rad + config_.q_margin_rad)
      return SensorCheck::OutOfRange;
    if (std::fabs(s.qd_rad_s[static_cast<unsigned>(j)]) > config_.qd_limit_factor * lim.qd_max_rad_s)
      return SensorCheck::OutOfRange;
  }
  return SensorCheck::Ok;
}

ClampCounts Supervisor::clamp_commands(fw::Commands& c, std::uint8_t gait_raw) const noexcept {
  const CommandLimits& L = config_.commands;
  const fw::Commands defaults{};
  ClampCounts n;
  auto field = [&n](float& x, float def, float lo, float hi) noexcept {
    if (!finite(x)) {
      x = def;
      ++n.replaced;
    } else if (clamp_to(x, lo, hi)) {
      ++n.clamped;
    }
  };
  field(c.vx_mps, defaults.vx_mps, L.vx_min_mps, L.vx_max_mps);
  field(c.vy_mps, defaults.vy_mps, L.vy_min_mps, L.vy_max_mps);
  field(c.wz_rad_s, defaults.wz_rad_s, L.wz_min_rad_s, L.wz_max_rad_s);
  field(c.freq_hz, defaults.freq_hz, L.freq_min_hz, L.freq_max_hz);
  field(c.duty, defaults.duty, L.duty_min, L.duty_max);
  field(c.com_height_offset_m, defaults.com_height_offset_m, L.com_offset_min_m, L.com_offset_max_m);
  field(c.swing_height_m, defaults.swing_height_m, L.swing_min_m, L.swing_max_m);
  field(c.pitch_rad, defaults.pitch_rad, L.pitch_min_rad, L.pitch_max_rad);
  if (gait_raw >= fw::kNumGaits) {
    c.gait = defaults.gait;
    ++n.replaced;
  }
  return n;
}

ClampCounts Supervisor::clamp_actuation(const fw::Sensors& s, fw::Actuation& a) const noexcept {
  ClampCounts n;
  if (!all_finite(a.q_des_rad) || !all_finite(a.qd_des_rad_s) || !all_finite(a.kp_nm_rad) ||
      !all_finite(a.kd_nm_s_rad) || !all_finite(a.tau_ff_nm)) {
    damping_actuation(s.q_rad, a);
    n.replaced = 1;
    return n;
  }
  for (int j = 0; j < fw::kNumJoints; ++j) {
    const auto u = static_cast<unsigned>(j);
    const fw::JointLimits& lim = robot_->limits[u % fw::kJointsPerLeg];
    if (clamp_to(a.q_des_rad[u], lim.q_min_rad, lim.q_max_rad)) ++n.position;
    bool clamped = clamp_to(a.kp_nm_rad[u], 0.0f, config_.kp_max_nm_rad);
    clamped |= clamp_to(a.kd_nm_s_rad[u], 0.0f, config_.kd_max_nm_s_rad);
    clamped |= clamp_to(a.qd_des_rad_s[u], -lim.qd_max_rad_s, lim.qd_max_rad_s);
    clamped |= clamp_to(a.tau_ff_nm[u], -lim.tau_max_nm, lim.tau_max_nm);
    // PD torque the motor would apply now; beyond the limit, move q_des so that it is exactly
    // at the limit (the motor driver clamps too, this keeps the command consistent).
    const float tau_damp = a.kd_nm_s_rad[u] * (a.qd_des_rad_s[u] - s.qd_rad_s[u]);
    const float tau = a.kp_nm_rad[u] * (a.q_des_rad[u] - s.q_rad[u]) + tau_damp + a.tau_ff_nm[u];
    if (std::fabs(tau) > lim.tau_max_nm) {
      clamped = true;
      if (a.kp_nm_rad[u] > 0.0f) {
        const float target = tau > 0.0f ? lim.tau_max_nm : -lim.tau_max_nm;
        a.q_des_rad[u] = s.q_rad[u] + (target - tau_damp - a.tau_ff_nm[u]) / a.kp_nm_rad[u];
        if (clamp_to(a.q_des_rad[u], lim.q_min_rad, lim.q_max_rad)) ++n.position;
      }
    }
    if (clamped) ++n.clamped;
  }
  return n;
}

void Supervisor::damping_actuation(const fw::JointVec& q_rad, fw::Actuation& a) const noexcept {
  for (int j = 0; j < fw::kNumJoints; ++j) {
    const auto u = static_cast<unsigned>(j);
    const fw::JointLimits& lim = robot_->limits[u % fw::kJointsPerLeg];
    float q = std::isfinite(q_rad[u]) ? q_rad[u] : robot_->default_q_rad[u];
    clamp_to(q, lim.q_min_rad, lim.q_max_rad);
    a.q_des_rad[u] = q;
    a.qd_des_rad_s[u] = 0.0f;
    a.kp_nm_rad[u] = 0.0f;
    a.kd_nm_s_rad[u] = config_.damping_kd_nm_s_rad;
    a.tau_ff_nm[u] = 0.0f;
  }
}

}  // namespace quadfx::app
