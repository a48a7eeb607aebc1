// The 12 joints as three vectors of four Helium (MVE) lanes, and fastmath's sine and cosine in
// four lanes: what the Cortex-M55 paths of the controller core and the safety supervisor share. QUADFX_FW_MVE is 1 on a core with MVE
// floating point (unless QUADFX_FW_NO_MVE is defined), else 0 and nothing else is declared.
// Those paths compute the same IEEE operations as the scalar code beside them, so their
// results are bit for bit the scalar ones (target tests in tests/link/target_link.cpp).
#pragma once

#if defined(__ARM_FEATURE_MVE) && (__ARM_FEATURE_MVE & 2) && !defined(QUADFX_FW_NO_MVE)
#include <arm_mve.h>

#include <cstdint>
#include <cstring>

#include "quadfx/fw/fastmath.hpp"
#include "quadfx/fw/robot.hpp"
#include "quadfx/fw/types.hpp"

#define QUADFX_FW_MVE 1

namespace quadfx::fw::lanes {

static_assert(kNumJoints == 12 && kJointsPerLeg == 3 && sizeof(JointLimits) == 16,
              "three groups of four lanes; joint j's limits are limits[j % 3], gathered");

/// Four floats from p (4-byte aligned) and to p. Through memcpy, not vld1q_f32 / vst1q_f32:
/// GCC 12's MVE header passes those an int pointer, so under strict aliasing the compiler may
/// move float accesses of the same memory across them (seen: a float read hoisted above the
/// vst1q that wrote it). memcpy aliases everything and compiles to the same VLDRW / VSTRW.
inline float32x4_t load(const float* p) noexcept {
  float32x4_t v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(float* p, float32x4_t v) noexcept { std::memcpy(p, &v, sizeof v); }

/// Byte offsets into RobotDescription::limits of joint j's JointLimits, lanes j = 4g..4g+3.
alignas(16) inline constexpr std::uint32_t kLimitOffsets[3][4] = {{0, 16, 32, 0}, {16, 32, 0, 16}, {32, 0, 16, 32}};

/// The limits of joints 4g..4g+3 as lanes (one group at a time keeps the vectors in the eight
/// Q registers).
struct JointLimitLanes {
  float32x4_t q_min, q_max, tau_max, qd_max;
  JointLimitLanes(const RobotDescription& robot, unsigned g) noexcept {
    const float* lim = &robot.limits[0].q_min_rad;
    const uint32x4_t off = vld1q_u32(kLimitOffsets[g]);
    q_min = vldrwq_gather_offset_f32(lim, off);
    q_max = vldrwq_gather_offset_f32(lim + 1, off);
    tau_max = vldrwq_gather_offset_f32(lim + 2, off);
    qd_max = vldrwq_gather_offset_f32(lim + 3, off);
  }
};

/// Lane l of a predicate (its bits 4l..4l+3) to bit l.
inline std::uint32_t lane_bits(mve_pred16_t p) noexcept {
  return (p & 1u) | ((p >> 3) & 2u) | ((p >> 6) & 4u) | ((p >> 9) & 8u);
}

/// lo <= x <= hi in the lanes of p, false for a NaN (vcmpge only: MVE's le and lt hold for
/// unordered operands).
inline mve_pred16_t within(float32x4_t x, float32x4_t lo, float32x4_t hi, mve_pred16_t p = 0xFFFF) noexcept {
  return vcmpgeq_m_f32(hi, x, vcmpgeq_m_f32(x, lo, p));
}

/// x < lo ? lo : (x > hi ? hi : x) lane by lane (fw::clampf; a NaN stays NaN).
inline float32x4_t clamp(float32x4_t x, float32x4_t lo, float32x4_t hi) noexcept {
  x = vpselq_f32(lo, x, vcmpgtq_f32(lo, x));
  return vpselq_f32(hi, x, vcmpgtq_f32(x, hi));
}

// fastmath's kernels lane by lane, operation for operation as the compiler builds the scalar
// ones on this core (its FMA contractions made explicit), so the same bits; r in [-pi/4, pi/4].
/// detail::kernel_sin: r + (r z) (S1 + z ps), ps = S2 + z (S3 + z (S4 + z (S5 + z S6))).
inline float32x4_t kernel_sin(float32x4_t r, float32x4_t z) noexcept {
  using namespace detail;
  float32x4_t ps = vfmaq_f32(vdupq_n_f32(kS5), z, vdupq_n_f32(kS6));
  ps = vfmaq_f32(vdupq_n_f32(kS2), z, vfmaq_f32(vdupq_n_f32(kS3), z, vfmaq_f32(vdupq_n_f32(kS4), z, ps)));
  return vfmaq_f32(r, vmulq_f32(r, z), vfmaq_f32(vdupq_n_f32(kS1), z, ps));
}
/// detail::kernel_cos: 1 - (0.5 z - z pc), pc = z (C1 + z (C2 + ... z C6)).
inline float32x4_t kernel_cos(float32x4_t z) noexcept {
  using namespace detail;
  float32x4_t p = vfmaq_f32(vdupq_n_f32(kC5), z, vdupq_n_f32(kC6));
  p = vfmaq_f32(vdupq_n_f32(kC3), z, vfmaq_f32(vdupq_n_f32(kC4), z, p));
  p = vfmaq_f32(vdupq_n_f32(kC1), z, vfmaq_f32(vdupq_n_f32(kC2), z, p));
  const float32x4_t pc = vmulq_f32(z, p);
  return vsubq_f32(vdupq_n_f32(1.0f), vfmaq_n_f32(vnegq_f32(vmulq_f32(z, pc)), z, 0.5f));
}
/// The quadrant's value: (q odd ? b : a), negated where `negate` has bit 1 set.
inline float32x4_t quadrant_select(uint32x4_t q, float32x4_t a, float32x4_t b, uint32x4_t negate) noexcept {
  const float32x4_t v = vpselq_f32(b, a, vcmpeqq_u32(vandq_u32(q, vdupq_n_u32(1u)), vdupq_n_u32(1u)));
  return vreinterpretq_f32_u32(veorq_u32(vreinterpretq_u32_f32(v), vshlq_n_u32(vandq_u32(negate, vdupq_n_u32(2u)), 30)));
}

/// fw::sin_turns in each lane, for |t| < 2^20 (the caller checks).
inline float32x4_t sin_turns(float32x4_t t) noexcept {
  const float32x4_t t4 = vmulq_n_f32(t, 4.0f);  // exact
  const float32x4_t shifted = vaddq_n_f32(t4, detail::kRoundShift);
  const float32x4_t r = vmulq_n_f32(vsubq_f32(t4, vsubq_n_f32(shifted, detail::kRoundShift)), 1.57079632679489661923f);
  const float32x4_t z = vmulq_f32(r, r);
  const uint32x4_t q = vreinterpretq_u32_f32(shifted);  // its low two bits (detail::rounded_int)
  return quadrant_select(q, kernel_sin(r, z), kernel_cos(z), q);
}

/// fw::sin_cos in each lane, for |x| < 200 (the caller checks).
inline void sin_cos(float32x4_t x, float32x4_t& s, float32x4_t& c) noexcept {
  const float32x4_t half = vpselq_f32(vdupq_n_f32(0.5f), vdupq_n_f32(-0.5f), vcmpgeq_n_f32(x, 0.0f));
  const int32x4_t k = vcvtq_s32_f32(vaddq_f32(vmulq_n_f32(x, detail::kTwoOverPi), half));  // toward 0
  const float32x4_t kf = vcvtq_f32_s32(k);
  const float32x4_t r =
      vfmsq_f32(vfmsq_f32(x, kf, vdupq_n_f32(detail::kPio2_1)), kf, vdupq_n_f32(detail::kPio2_1t));
  const float32x4_t z = vmulq_f32(r, r);
  const float32x4_t sr = kernel_sin(r, z), cr = kernel_cos(z);
  const uint32x4_t q = vreinterpretq_u32_s32(k);
  s = quadrant_select(q, sr, cr, q);                             // sr, cr, -sr, -cr
  c = quadrant_select(q, cr, sr, vaddq_n_u32(q, 1u));            // cr, -sr, -cr, sr
}

}  // namespace quadfx::fw::lanes

#else
#define QUADFX_FW_MVE 0
#endif
