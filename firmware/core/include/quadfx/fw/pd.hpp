// The joint PD law, one definition for the motor model of the simulator (host_sim/src/world.cpp)
// and the board's safety supervisor (firmware/app/src/safety.cpp):
//
//   tau = kp (q_des - q) + kd (qd_des - qd) + tau_ff
//
// applied by the motor driver at its own rate on its own encoder readings, then limited by the
// motor's torque-speed envelope (motor_torque). Header-only, constexpr / inline, no heap.
//
// pd_torque_bound_over_period: what the supervisor limits. The actuation is held for a whole
// control period T while the joint moves, so the torque the driver produces changes within the
// period. Split the PD torque into the position part P = kp (q_des - q), the velocity part
// V = kd (qd_des - qd) and F = tau_ff. Over the period:
//   * P drifts by kp times the distance the joint travels; the joint speed stays between the
//     measured qd and the target qd_des while the PD pulls it there, so |dP| <= kp max(|qd|,
//     |qd_des|) T (= D);
//   * V decays from its start value towards 0 as the damping brings qd to qd_des; at worst it is
//     still V, at best it is gone, and the torque is linear in it.
// Hence max over the period of |tau| <= max(|F + P + V|, |F + P|) + D: the bound used here. It
// limits P and V jointly (not each field alone): an actuation whose velocity part cancels an
// oversized position part passes the start-of-period check but not this one.
#pragma once

#include "quadfx/fw/robot.hpp"
#include "quadfx/fw/types.hpp"

namespace quadfx::fw {

constexpr float pd_abs(float x) noexcept { return x < 0.0f ? -x : x; }
constexpr float pd_max(float a, float b) noexcept { return a > b ? a : b; }

/// The PD law at the state (q, qd), before any motor limit.
constexpr float pd_torque(float kp, float kd, float q_des, float qd_des, float tau_ff, float q,
                          float qd) noexcept {
  return kp * (q_des - q) + kd * (qd_des - qd) + tau_ff;
}

/// The PD law for joint j of an actuation at the state (q, qd).
constexpr float pd_torque(const Actuation& a, unsigned j, float q, float qd) noexcept {
  return pd_torque(a.kp_nm_rad[j], a.kd_nm_s_rad[j], a.q_des_rad[j], a.qd_des_rad_s[j], a.tau_ff_nm[j], q, qd);
}

/// The motor's limits on a commanded torque: the driving torque (same sign as qd) vanishes
/// linearly at the speed limit, and every torque is clamped to the joint's torque limit.
constexpr float motor_torque(float tau, float qd, const JointLimits& lim) noexcept {
  if (tau * qd > 0.0f) {
    const float f = 1.0f - pd_abs(qd) / lim.qd_max_rad_s;
    const float avail = lim.tau_max_nm * (f > 0.0f ? f : 0.0f);
    tau = tau < -avail ? -avail : (tau > avail ? avail : tau);
  }
  return tau < -lim.tau_max_nm ? -lim.tau_max_nm : (tau > lim.tau_max_nm ? lim.tau_max_nm : tau);
}

/// The parts of the PD torque at the start of a period of length period_s (see the header).
struct PdParts {
  float position;  // P = kp (q_des - q)
  float velocity;  // V = kd (qd_des - qd)
  float ff;        // F = tau_ff
  float drift;     // D = kp max(|qd|, |qd_des|) T
};

constexpr PdParts pd_parts(float kp, float kd, float q_des, float qd_des, float tau_ff, float q, float qd,
                           float period_s) noexcept {
  return PdParts{kp * (q_des - q), kd * (qd_des - qd), tau_ff, kp * pd_max(pd_abs(qd), pd_abs(qd_des)) * period_s};
}

/// Largest |tau| the PD law produces over the period: max(|F + P + V|, |F + P|) + D.
constexpr float pd_torque_bound(const PdParts& p) noexcept {
  const float fp = p.ff + p.position;
  return pd_max(pd_abs(fp + p.velocity), pd_abs(fp)) + p.drift;
}

constexpr float pd_torque_bound_over_period(const Actuation& a, unsigned j, float q, float qd,
                                            float period_s) noexcept {
  return pd_torque_bound(pd_parts(a.kp_nm_rad[j], a.kd_nm_s_rad[j], a.q_des_rad[j], a.qd_des_rad_s[j],
                                  a.tau_ff_nm[j], q, qd, period_s));
}

}  // namespace quadfx::fw
