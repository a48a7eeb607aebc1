#include "quadfx/app/safety.hpp"

#include <cmath>
#include <cstddef>
#include <limits>

#include "quadfx/fw/joint_lanes.hpp"

namespace quadfx::app {

namespace {

constexpr std::uint32_t kAllJoints = (1u << fw::kNumJoints) - 1u;

bool finite(float x) noexcept { return std::isfinite(x); }

/// lo <= x <= hi, false for a NaN.
bool within(float x, float lo, float hi) noexcept { return x >= lo && x <= hi; }

#if QUADFX_FW_MVE
using fw::lanes::JointLimitLanes;
using fw::lanes::lane_bits;
/// a > b ? a : b, lane by lane (fw::pd_max).
inline float32x4_t max_gt(float32x4_t a, float32x4_t b) noexcept { return vpselq_f32(a, b, vcmpgtq_f32(a, b)); }
#endif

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
#if QUADFX_FW_MVE
  // Helium: the same comparisons four joints at a time (vcmpge only: a NaN fails them).
  mve_pred16_t p = 0xFFFF;
#pragma GCC unroll 1
  for (unsigned k = 0; k < 3; ++k) {  // joints 4k..4k+3
    const JointLimitLanes lim(*robot_, k);
    const float32x4_t q = fw::lanes::load(&s.q_rad[4 * k]);
    p = vcmpgeq_m_f32(q, vsubq_n_f32(lim.q_min, config_.q_margin_rad), p);
    p = vcmpgeq_m_f32(vaddq_n_f32(lim.q_max, config_.q_margin_rad), q, p);
    p = vcmpgeq_m_f32(vmulq_n_f32(lim.qd_max, config_.qd_limit_factor), vabsq_f32(fw::lanes::load(&s.qd_rad_s[4 * k])), p);
  }
  ok &= p == 0xFFFF;
#else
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
#endif
  return ok ? SensorCheck::Ok : check_sensors_in_order(s);
}

ClampCounts Supervisor::clamp_commands(fw::Commands& c, std::uint8_t gait_raw) const noexcept {
  const CommandLimits& L = config_.commands;
#if QUADFX_FW_MVE
  // Helium: every field within its range (the common case; a NaN fails vcmpge) and a known
  // gait: nothing to clamp or replace, the counts are zero.
  {
    static_assert(offsetof(fw::Commands, freq_hz) == 16 && offsetof(fw::Commands, pitch_rad) == 32 &&
                      sizeof(fw::CommandRange) == 8 && offsetof(CommandLimits, pitch_rad) == 56,
                  "field and range offsets of the gathers");
    alignas(16) static constexpr std::uint32_t kFieldOffsets[2][4] = {{0, 4, 8, 16}, {20, 24, 28, 32}};
    alignas(16) static constexpr std::uint32_t kRangeOffsets[2][4] = {{0, 8, 16, 24}, {32, 40, 48, 56}};
    const float* field0 = &c.vx_mps;
    const float* min0 = &L.vx_mps.min;
    mve_pred16_t p = 0xFFFF;
    for (unsigned k = 0; k < 2; ++k) {
      const float32x4_t x = vldrwq_gather_offset_f32(field0, vld1q_u32(kFieldOffsets[k]));
      const uint32x4_t range = vld1q_u32(kRangeOffsets[k]);
      p = fw::lanes::within(x, vldrwq_gather_offset_f32(min0, range), vldrwq_gather_offset_f32(min0 + 1, range), p);
    }
    if (p == 0xFFFF && gait_raw < fw::kNumGaits) return ClampCounts{};
  }
#endif
  const fw::Commands defaults{};
  ClampCounts n;
  auto field = [&n](float& x, float def, const fw::CommandRange& r) noexcept {
    if (!finite(x)) {
      x = def;
      ++n.replaced;
    } else if (clamp_to(x, r.min, r.max)) {
      ++n.clamped;
    }
  };
  field(c.vx_mps, defaults.vx_mps, L.vx_mps);
  field(c.vy_mps, defaults.vy_mps, L.vy_mps);
  field(c.wz_rad_s, defaults.wz_rad_s, L.wz_rad_s);
  field(c.freq_hz, defaults.freq_hz, L.freq_hz);
  field(c.duty, defaults.duty, L.duty);
  field(c.com_height_offset_m, defaults.com_height_offset_m, L.com_height_offset_m);
  field(c.swing_height_m, defaults.swing_height_m, L.swing_height_m);
  field(c.pitch_rad, defaults.pitch_rad, L.pitch_rad);
  if (gait_raw >= fw::kNumGaits) {
    c.gait = defaults.gait;
    ++n.replaced;
  }
  return n;
}

namespace {

/// Brings one joint's PD torque bound over the period within `limit` (see pd.hpp):
///   1. the drift D = kp max(|qd|, |qd_des|) T takes at most half of the limit (kp lowered);
///   2. tau_ff within the rest R = limit - D;
///   3. |F + V| <= R: qd_des moved towards qd (inside the speed range), kd lowered if that is
///      not enough (a measured speed beyond the range);
///   4. |F + P| <= R and |F + P + V| <= R: q_des moved towards q (inside the joint range), kp
///      lowered if that is not enough (a measured angle beyond the range).
/// Each step keeps the earlier ones true, so the bound is max(|F+P+V|, |F+P|) + D <= limit up
/// to rounding. Returns true when anything changed; `position` when q_des was moved.
bool limit_joint_torque(float& q_des, float& qd_des, float& kp, float& kd, float& tau_ff, float q, float qd,
                        const fw::JointLimits& lim, float limit, float period_s, bool& position) noexcept {
  bool changed = false;
  const float speed = fw::pd_max(std::fabs(qd), std::fabs(qd_des)) * period_s;
  if (kp * speed > 0.5f * limit) {
    kp = 0.5f * limit / speed;
    changed = true;
  }
  const float rest = limit - kp * speed;
  changed |= clamp_to(tau_ff, -rest, rest);
  // 3. velocity part into [-rest - F, rest - F]
  const float v_lo = -rest - tau_ff, v_hi = rest - tau_ff;
  float v = kd * (qd_des - qd);
  if (!(v >= v_lo && v <= v_hi)) {
    changed = true;
    const float target = v > v_hi ? v_hi : v_lo;
    qd_des = qd + target / kd;  // kd > 0 here: v != 0
    clamp_to(qd_des, -lim.qd_max_rad_s, lim.qd_max_rad_s);
    v = kd * (qd_des - qd);
    if (!(v >= v_lo && v <= v_hi)) {
      // target / dv is below kd in exact arithmetic (v was beyond target); the min keeps
      // rounding (dv of a few ulp) from raising the gain.
      const float dv = qd_des - qd;
      const float k = dv != 0.0f ? target / dv : 0.0f;
      kd = k >= 0.0f && k < kd ? k : (k >= 0.0f ? kd : 0.0f);
      v = kd * dv;
    }
  }
  // 4. position part into [-rest - F, rest - F] and [-rest - F - V, rest - F - V]
  const float p_lo = fw::pd_max(-rest - tau_ff, -rest - tau_ff - v);
  const float p_hi = -fw::pd_max(-(rest - tau_ff), -(rest - tau_ff - v));
  float p = kp * (q_des - q);
  if (!(p >= p_lo && p <= p_hi)) {
    changed = true;
    const float target = p > p_hi ? p_hi : p_lo;
    q_des = q + target / kp;  // kp > 0 here: p != 0
    if (clamp_to(q_des, lim.q_min_rad, lim.q_max_rad)) position = true;
    p = kp * (q_des - q);
    if (!(p >= p_lo && p <= p_hi)) {
      const float dq = q_des - q;
      const float k = dq != 0.0f ? target / dq : 0.0f;
      kp = k >= 0.0f && k < kp ? k : (k >= 0.0f ? kp : 0.0f);
    }
  }
  return changed;
}

}  // namespace

std::uint32_t Supervisor::joints_in_range(const fw::Actuation& a, bool vector) const noexcept {
  std::uint32_t mask = 0;
#if QUADFX_FW_MVE
  if (vector) {
    const float32x4_t zero = vdupq_n_f32(0.0f), kp_max = vdupq_n_f32(config_.kp_max_nm_rad),
                      kd_max = vdupq_n_f32(config_.kd_max_nm_s_rad);
#pragma GCC unroll 1
    for (unsigned g = 0; g < 3; ++g) {
      const JointLimitLanes lim(*robot_, g);
      mve_pred16_t p = fw::lanes::within(fw::lanes::load(&a.q_des_rad[4 * g]), lim.q_min, lim.q_max);
      p = fw::lanes::within(fw::lanes::load(&a.kp_nm_rad[4 * g]), zero, kp_max, p);
      p = fw::lanes::within(fw::lanes::load(&a.kd_nm_s_rad[4 * g]), zero, kd_max, p);
      p = fw::lanes::within(fw::lanes::load(&a.qd_des_rad_s[4 * g]), vnegq_f32(lim.qd_max), lim.qd_max, p);
      p = fw::lanes::within(fw::lanes::load(&a.tau_ff_nm[4 * g]), vnegq_f32(lim.tau_max), lim.tau_max, p);
      mask |= lane_bits(p) << (4 * g);
    }
    return mask;
  }
#endif
  (void)vector;
  for (unsigned u = 0; u < static_cast<unsigned>(fw::kNumJoints); ++u) {
    const fw::JointLimits& lim = robot_->limits[u % fw::kJointsPerLeg];
    if (within(a.q_des_rad[u], lim.q_min_rad, lim.q_max_rad) && within(a.kp_nm_rad[u], 0.0f, config_.kp_max_nm_rad) &&
        within(a.kd_nm_s_rad[u], 0.0f, config_.kd_max_nm_s_rad) &&
        within(a.qd_des_rad_s[u], -lim.qd_max_rad_s, lim.qd_max_rad_s) &&
        within(a.tau_ff_nm[u], -lim.tau_max_nm, lim.tau_max_nm))
      mask |= 1u << u;
  }
  return mask;
}

std::uint32_t Supervisor::joints_within_torque_bound(const fw::Sensors& s, const fw::Actuation& a,
                                                      bool vector) const noexcept {
  std::uint32_t mask = 0;
#if QUADFX_FW_MVE
  if (vector) {
    // fw::pd_torque_bound_over_period four joints at a time, operation for operation:
    // max(|F + P + V|, |F + P|) + (kp max(|qd|, |qd_des|)) T. vabs clears the sign of a -0
    // where fw::pd_abs keeps it: the same magnitudes, so the same comparison.
    const float margin = 1.0f - config_.torque_margin;
    const float32x4_t huge = vdupq_n_f32(std::numeric_limits<float>::max());
#pragma GCC unroll 1
    for (unsigned g = 0; g < 3; ++g) {
      const float32x4_t limit = vmulq_n_f32(JointLimitLanes(*robot_, g).tau_max, margin);
      const float32x4_t q = fw::lanes::load(&s.q_rad[4 * g]), qd = fw::lanes::load(&s.qd_rad_s[4 * g]);
      const float32x4_t kp = fw::lanes::load(&a.kp_nm_rad[4 * g]), kd = fw::lanes::load(&a.kd_nm_s_rad[4 * g]);
      const float32x4_t qd_des = fw::lanes::load(&a.qd_des_rad_s[4 * g]);
      const float32x4_t position = vmulq_f32(kp, vsubq_f32(fw::lanes::load(&a.q_des_rad[4 * g]), q));
      const float32x4_t velocity = vmulq_f32(kd, vsubq_f32(qd_des, qd));
      const float32x4_t drift = vmulq_n_f32(vmulq_f32(kp, max_gt(vabsq_f32(qd), vabsq_f32(qd_des))), config_.period_s);
      const float32x4_t fp = vaddq_f32(fw::lanes::load(&a.tau_ff_nm[4 * g]), position);
      const float32x4_t bound = vaddq_f32(max_gt(vabsq_f32(vaddq_f32(fp, velocity)), vabsq_f32(fp)), drift);
      mve_pred16_t p = vcmpgeq_f32(huge, vabsq_f32(q));  // finite (NaN fails)
      p = vcmpgeq_m_f32(huge, vabsq_f32(qd), p);
      p = vcmpgeq_m_f32(limit, bound, p);
      mask |= lane_bits(p) << (4 * g);
    }
    return mask;
  }
#endif
  (void)vector;
  for (unsigned u = 0; u < static_cast<unsigned>(fw::kNumJoints); ++u) {
    const float limit = robot_->limits[u % fw::kJointsPerLeg].tau_max_nm * (1.0f - config_.torque_margin);
    const float q = s.q_rad[u], qd = s.qd_rad_s[u];
    if (finite(q) && finite(qd) && fw::pd_torque_bound_over_period(a, u, q, qd, config_.period_s) <= limit)
      mask |= 1u << u;
  }
  return mask;
}

ClampCounts Supervisor::clamp_actuation(const fw::Sensors& s, fw::Actuation& a) const noexcept {
  // Every field of the actuation goes through a clamp; a NaN fails both of a clamp's
  // comparisons and an infinity is beyond one of its bounds, so the non-finite values are
  // caught on the clamps' own (rare) paths instead of in a separate pass over the 60 values.
  // A non-finite value anywhere means damping for the whole actuation and no other counts,
  // as if it had been found first (the clamps' partial results are overwritten); the damping
  // output then goes through the torque limits like any other.
  std::uint32_t clamped_joints = 0, position_joints = 0;  // bit per joint
  bool finite_all = true;
  auto clamp = [&finite_all](float& x, float lo, float hi) noexcept {
    if (x >= lo && x <= hi) return false;  // NaN: neither
    finite_all &= finite(x);
    return clamp_to(x, lo, hi);
  };
#if QUADFX_FW_MVE
  // Helium: the joints in range (almost always all of them) found four at a time; the loops
  // below visit only the others.
  for (std::uint32_t todo = kAllJoints & ~joints_in_range(a); todo != 0; todo &= todo - 1u) {
    const auto u = static_cast<unsigned>(__builtin_ctz(todo));
#else
  for (unsigned u = 0; u < static_cast<unsigned>(fw::kNumJoints); ++u) {
#endif
    const fw::JointLimits& lim = robot_->limits[u % fw::kJointsPerLeg];
    if (clamp(a.q_des_rad[u], lim.q_min_rad, lim.q_max_rad)) position_joints |= 1u << u;
    bool clamped = clamp(a.kp_nm_rad[u], 0.0f, config_.kp_max_nm_rad);
    clamped |= clamp(a.kd_nm_s_rad[u], 0.0f, config_.kd_max_nm_s_rad);
    clamped |= clamp(a.qd_des_rad_s[u], -lim.qd_max_rad_s, lim.qd_max_rad_s);
    clamped |= clamp(a.tau_ff_nm[u], -lim.tau_max_nm, lim.tau_max_nm);
    if (clamped) clamped_joints |= 1u << u;
  }
  if (!finite_all) damping_actuation(s.q_rad, a);
  // The torque bound over the period, joint by joint (after a fault: of the damping output).
#if QUADFX_FW_MVE
  for (std::uint32_t todo = kAllJoints & ~joints_within_torque_bound(s, a); todo != 0; todo &= todo - 1u) {
    const auto u = static_cast<unsigned>(__builtin_ctz(todo));
#else
  for (unsigned u = 0; u < static_cast<unsigned>(fw::kNumJoints); ++u) {
#endif
    const fw::JointLimits& lim = robot_->limits[u % fw::kJointsPerLeg];
    const float limit = lim.tau_max_nm * (1.0f - config_.torque_margin);
    const float q = s.q_rad[u], qd = s.qd_rad_s[u];
    if (!(finite(q) && finite(qd))) {
      // No state to bound the PD torque on: no torque at all from this joint.
      a.kp_nm_rad[u] = a.kd_nm_s_rad[u] = a.tau_ff_nm[u] = a.qd_des_rad_s[u] = 0.0f;
      clamped_joints |= 1u << u;
      continue;
    }
    // Fast path: the bound within the limit (the common case).
    if (fw::pd_torque_bound_over_period(a, u, q, qd, config_.period_s) <= limit) continue;
    bool position = false;
    limit_joint_torque(a.q_des_rad[u], a.qd_des_rad_s[u], a.kp_nm_rad[u], a.kd_nm_s_rad[u], a.tau_ff_nm[u], q, qd,
                       lim, limit, config_.period_s, position);
    if (!(fw::pd_torque_bound_over_period(a, u, q, qd, config_.period_s) <= lim.tau_max_nm)) {
      // Rounding beat the margin (never seen): no PD torque from this joint rather than too much.
      a.kp_nm_rad[u] = a.kd_nm_s_rad[u] = a.tau_ff_nm[u] = 0.0f;
    }
    clamped_joints |= 1u << u;
    if (position) position_joints |= 1u << u;
  }
  ClampCounts n;
  if (!finite_all) {
    n.replaced = 1;
    return n;
  }
  for (unsigned u = 0; u < static_cast<unsigned>(fw::kNumJoints); ++u) {
    n.clamped += (clamped_joints >> u) & 1u;
    n.position += (position_joints >> u) & 1u;
  }
  return n;
}

LimitViolation Supervisor::check_actuation(const fw::Sensors& s, const fw::Actuation& a) const noexcept {
  LimitViolation v;
  for (unsigned u = 0; u < static_cast<unsigned>(fw::kNumJoints); ++u) {
    const fw::JointLimits& lim = robot_->limits[u % fw::kJointsPerLeg];
    const float q_des = a.q_des_rad[u], qd_des = a.qd_des_rad_s[u], kp = a.kp_nm_rad[u], kd = a.kd_nm_s_rad[u],
                ff = a.tau_ff_nm[u];
    LimitViolation j;
    j.non_finite = !(finite(q_des) && finite(qd_des) && finite(kp) && finite(kd) && finite(ff));
    j.target_out = !(q_des >= lim.q_min_rad && q_des <= lim.q_max_rad && std::fabs(qd_des) <= lim.qd_max_rad_s);
    j.gain_out = !(kp >= 0.0f && kp <= config_.kp_max_nm_rad && kd >= 0.0f && kd <= config_.kd_max_nm_s_rad &&
                   std::fabs(ff) <= lim.tau_max_nm);
    const float q = s.q_rad[u], qd = s.qd_rad_s[u];
    float bound = 0.0f;
    if (finite(q) && finite(qd)) {
      bound = fw::pd_torque_bound_over_period(a, u, q, qd, config_.period_s);
    } else if (kp != 0.0f || kd != 0.0f || ff != 0.0f) {
      bound = std::numeric_limits<float>::infinity();  // a torque on a joint with no state
    }
    if (!(bound <= lim.tau_max_nm)) j.torque_excess = std::isnan(bound) ? bound : bound - lim.tau_max_nm;
    if (j.non_finite || j.target_out || j.gain_out || j.torque_excess != 0.0f) {
      j.joint = static_cast<int>(u);
      return j;
    }
  }
  return v;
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
