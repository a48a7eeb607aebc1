// The 12 joints as three vectors of four Helium (MVE) lanes: what the Cortex-M55 paths of the
// controller core and the safety supervisor share. QUADFX_FW_MVE is 1 on a core with MVE
// floating point (unless QUADFX_FW_NO_MVE is defined), else 0 and nothing else is declared.
// Those paths compute the same IEEE operations as the scalar code beside them, so their
// results are bit for bit the scalar ones (target tests in tests/link/target_link.cpp).
#pragma once

#if defined(__ARM_FEATURE_MVE) && (__ARM_FEATURE_MVE & 2) && !defined(QUADFX_FW_NO_MVE)
#include <arm_mve.h>

#include <cstdint>

#include "quadfx/fw/robot.hpp"
#include "quadfx/fw/types.hpp"

#define QUADFX_FW_MVE 1

namespace quadfx::fw::lanes {

static_assert(kNumJoints == 12 && kJointsPerLeg == 3 && sizeof(JointLimits) == 16,
              "three groups of four lanes; joint j's limits are limits[j % 3], gathered");

/// Byte offsets into RobotDescription::limits of joint j's JointLimits, lanes j = 4g..4g+3.
alignas(16) inline constexpr std::uint32_t kLimitOffsets[3][4] = {{0, 16, 32, 0}, {16, 32, 0, 16}, {32, 0, 16, 32}};

/// The joint limits as lanes: group g holds joints 4g..4g+3.
struct JointLimitLanes {
  float32x4_t q_min[3], q_max[3], tau_max[3], qd_max[3];
  explicit JointLimitLanes(const RobotDescription& robot) noexcept {
    const float* lim = &robot.limits[0].q_min_rad;
    for (unsigned g = 0; g < 3; ++g) {
      const uint32x4_t off = vld1q_u32(kLimitOffsets[g]);
      q_min[g] = vldrwq_gather_offset_f32(lim, off);
      q_max[g] = vldrwq_gather_offset_f32(lim + 1, off);
      tau_max[g] = vldrwq_gather_offset_f32(lim + 2, off);
      qd_max[g] = vldrwq_gather_offset_f32(lim + 3, off);
    }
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

}  // namespace quadfx::fw::lanes

#else
#define QUADFX_FW_MVE 0
#endif
