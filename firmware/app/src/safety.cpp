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

/// The checks in the order they are specified: every value finite, then the ranges.
SensorCheck Supervisor::check_sensors_in_order(const fw::Sensors& s) const noexcept {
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

SensorCheck Supervisor::check_sensors(const fw::Sensors& s) const noexcept {
  // Fast path: the range checks alone, each written so that NaN fails it (!(x <= limit)).
  // Every sensor value is in one of them and an infinity fails its range too, so passing all
  // of them means finite and in range: Ok, without the separate finiteness pass. Anything
  // else is rare and goes through the checks in their specified order, which decides
  // between NotFinite and OutOfRange exactly as before.
  const auto& g = s.projected_gravity;
  const float norm = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  bool ok = std::fabs(norm - 1.0f) <= config_.gravity_norm_tolerance;  // NaN or inf in g: false
  for (float w : s.omega_body_rad_s) ok &= std::fabs(w) <= config_.omega_max_rad_s;
  for (unsigned k = 0; k < static_cast<unsigned>(fw::kJointsPerLeg); ++k) {  // leg-major: no j % 3
    const fw::JointLimits& lim = robot_->limits[k];
    const float q_lo = lim.q_min_rad - config_.q_margin_rad, q_hi = lim.q_max_rad + config_.q_margin_rad;
    const float qd_max = config_.qd_limit_factor * lim.qd_max_rad_s;
    for (unsigned j = k; j < static_cast<unsigned>(fw::kNumJoints); j += static_cast<unsigned>(fw::kJointsPerLeg)) {
      const float q = s.q_rad[j];
      ok &= q >= q_lo && q <= q_hi;
      ok &= std::fabs(s.qd_rad_s[j]) <= qd_max;
    }
  }
  return ok ? SensorCheck::Ok : check_sensors_in_order(s);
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
  // Every field of the actuation goes through a clamp; a NaN fails both of a clamp's
  // comparisons and an infinity is beyond one of its bounds, so the non-finite values are
  // caught on the clamps' own (rare) paths instead of in a separate pass over the 60 values.
  // A non-finite value anywhere means damping for the whole actuation and no other counts,
  // as if it had been found first (the clamps' partial results are overwritten).
  ClampCounts n;
  bool finite_all = true;
  auto clamp = [&finite_all](float& x, float lo, float hi) noexcept {
    if (x >= lo && x <= hi) return false;  // NaN: neither
    finite_all &= finite(x);
    return clamp_to(x, lo, hi);
  };
  for (unsigned u = 0; u < static_cast<unsigned>(fw::kNumJoints); ++u) {
    const fw::JointLimits& lim = robot_->limits[u % fw::kJointsPerLeg];
    if (clamp(a.q_des_rad[u], lim.q_min_rad, lim.q_max_rad)) ++n.position;
    bool clamped = clamp(a.kp_nm_rad[u], 0.0f, config_.kp_max_nm_rad);
    clamped |= clamp(a.kd_nm_s_rad[u], 0.0f, config_.kd_max_nm_s_rad);
    clamped |= clamp(a.qd_des_rad_s[u], -lim.qd_max_rad_s, lim.qd_max_rad_s);
    clamped |= clamp(a.tau_ff_nm[u], -lim.tau_max_nm, lim.tau_max_nm);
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
  if (!finite_all) {
    damping_actuation(s.q_rad, a);
    n = ClampCounts{};
    n.replaced = 1;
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
