// Random and adversarial inputs for the supervisor's actuation limits, the same on the host
// (GoogleTest property test, the fuzz harness) and on the boards (target.link): no heap, no
// <random>, a xorshift generator so both draw the same cases.
//
// make_case(rng, s, a) fills a measured state and a controller output. The state: joint angles
// inside, at and just beyond the joint range (as far as the sensor check lets through, and
// further), speeds up to and beyond the sensor limit, now and then a non-finite value. The
// output: typical gains and targets, values at the limits, far beyond them, zero, denormal,
// infinite and NaN, in every field, plus the two patterns that once broke the limit (a large
// kd with a velocity target far from the measured speed and kp 0; q_des pinned at the joint
// limit with the joint beyond it).
#pragma once

#include <cstdint>
#include <limits>

#include "quadfx/fw/robot.hpp"
#include "quadfx/fw/types.hpp"

namespace quadfx::testing {

struct XorShift {
  std::uint32_t state = 2463534242u;
  std::uint32_t next() noexcept {
    std::uint32_t x = state;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    return state = x;
  }
  /// Uniform in [lo, hi).
  float uniform(float lo, float hi) noexcept {
    return lo + (hi - lo) * static_cast<float>(next() >> 8) * (1.0f / 16777216.0f);
  }
  bool chance(std::uint32_t one_in) noexcept { return next() % one_in == 0; }
};

/// One of the awkward floats, or `typical`.
inline float adversarial(XorShift& r, float typical, float limit) noexcept {
  switch (r.next() % 24) {
    case 0: return std::numeric_limits<float>::quiet_NaN();
    case 1: return std::numeric_limits<float>::infinity();
    case 2: return -std::numeric_limits<float>::infinity();
    case 3: return 1e30f;
    case 4: return -1e30f;
    case 5: return limit;
    case 6: return -limit;
    case 7: return 0.0f;
    case 8: return -0.0f;
    case 9: return std::numeric_limits<float>::denorm_min();
    case 10: return 10.0f * limit;
    case 11: return -10.0f * limit;
    case 12: return limit * 1.0000001f;
    default: return typical;
  }
}

/// `clean_state`: a state that passes the sensor check's ranges (as the loop guarantees).
inline void make_case(XorShift& r, const fw::RobotDescription& robot, bool clean_state, fw::Sensors& s,
                      fw::Actuation& a) noexcept {
  s = fw::Sensors{};
  const std::uint32_t pattern = r.next() % 8;
  for (unsigned j = 0; j < static_cast<unsigned>(fw::kNumJoints); ++j) {
    const fw::JointLimits& lim = robot.limits[j % fw::kJointsPerLeg];
    const float margin = clean_state ? 0.349f : 2.0f;
    float q = r.uniform(lim.q_min_rad - margin, lim.q_max_rad + margin);
    if (r.chance(6)) q = r.chance(2) ? lim.q_min_rad - margin : lim.q_max_rad + margin;
    float qd = r.uniform(-2.99f, 2.99f) * lim.qd_max_rad_s * (r.chance(3) ? 1.0f : 0.2f);
    if (!clean_state && r.chance(20)) qd = adversarial(r, qd, 3.0f * lim.qd_max_rad_s);
    if (!clean_state && r.chance(40)) q = adversarial(r, q, lim.q_max_rad);
    s.q_rad[j] = q;
    s.qd_rad_s[j] = qd;

    float q_des = q + r.uniform(-1.0f, 1.0f);
    float qd_des = r.uniform(-1.0f, 1.0f) * lim.qd_max_rad_s;
    float kp = r.uniform(0.0f, 120.0f), kd = r.uniform(0.0f, 12.0f);
    float ff = r.uniform(-1.5f, 1.5f) * lim.tau_max_nm;
    if (pattern == 1) {  // kp 0, kd large, velocity target far from the measured speed
      kp = 0.0f;
      kd = 10.0f;
      qd_des = r.chance(2) ? -30.0f : 30.0f;
    } else if (pattern == 2) {  // q_des pinned at the joint limit, the joint beyond it
      q_des = r.chance(2) ? lim.q_min_rad : lim.q_max_rad;
      kp = 100.0f;
      kd = r.uniform(0.0f, 10.0f);
    }
    a.q_des_rad[j] = r.chance(5) ? adversarial(r, q_des, lim.q_max_rad) : q_des;
    a.qd_des_rad_s[j] = r.chance(5) ? adversarial(r, qd_des, lim.qd_max_rad_s) : qd_des;
    a.kp_nm_rad[j] = r.chance(5) ? adversarial(r, kp, 100.0f) : kp;
    a.kd_nm_s_rad[j] = r.chance(5) ? adversarial(r, kd, 10.0f) : kd;
    a.tau_ff_nm[j] = r.chance(5) ? adversarial(r, ff, lim.tau_max_nm) : ff;
  }
  // Most cases with every field finite (the torque limits at work), the rest with a fault.
  if (!r.chance(4)) {
    for (unsigned j = 0; j < static_cast<unsigned>(fw::kNumJoints); ++j) {
      fw::JointVec* f[] = {&a.q_des_rad, &a.qd_des_rad_s, &a.kp_nm_rad, &a.kd_nm_s_rad, &a.tau_ff_nm};
      for (fw::JointVec* v : f) {
        const float x = (*v)[j];
        if (!(x - x == 0.0f)) (*v)[j] = 1e30f;  // NaN / inf -> a huge finite value
      }
    }
  }
}

}  // namespace quadfx::testing
