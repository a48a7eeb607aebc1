// A generated model's input stage (what Model::quantize_input calls): normalise, clip, quantise.
//
//   out[i] = Q::from_float(clip((raw[i] - mean[i]) * inv_std[i]))       for i < n
//   clip(v) = v < -c ? -c : (v > c ? c : v)  for c > 0 (a NaN passes), no clip for c == 0
// from_float (qformat.hpp) rounds half up and saturates to int16, NaN -> 0.
//
// Scalar loop everywhere; on Armv8.1-M with MVE floating point (Cortex-M55), 4 values per vector
// (the last 1 - 3 as one predicated vector):
// VSUB, VMUL, the clip by two GT compares and VPSELs (false for a NaN, as the scalar compares;
// MVE's VCMP LT would be true for one),
// * 2^F (exact), + 0.5, VCVTM (floor, saturating, NaN -> 0) and VQMOVNB (sat16): each float step
// is the scalar code's own IEEE single operation (round to nearest), and floor + sat16 gives what
// from_float's branches give (x >= 32767 -> 32767 and x <= -32768 -> -32768 included), so the
// integers are the same. A subnormal operand or result (which a unit in flush-to-zero mode would
// read as 0) is below 2^-126, so it moves no output: it is below half an ulp of any normal mean
// it is added to, and a value that small (times inv_std * 2^F < 2^100) rounds with the + 0.5 to
// 0.5 either way. target.kernels checks the vector path against the scalar loop on random,
// boundary, subnormal, infinite and NaN inputs. QUADFX_KERNELS_NO_MVE / QUADFX_KERNELS_PORTABLE
// keep the scalar loop.
#pragma once

#include <cstdint>

#include "quadfx/kernels/qformat.hpp"

#if defined(__ARM_FEATURE_MVE) && (__ARM_FEATURE_MVE & 2) && !defined(QUADFX_KERNELS_NO_MVE) && \
    !defined(QUADFX_KERNELS_PORTABLE)
#include <arm_mve.h>
#define QUADFX_NORMALIZE_MVE 1
#else
#define QUADFX_NORMALIZE_MVE 0
#endif

namespace quadfx::kern {

/// out[i] = Q::from_float(clip((raw[i] - mean[i]) * inv_std[i])), i in [first, n) (scalar).
template <class Q>
inline void normalize_quantize_scalar(const float* raw, const float* mean, const float* inv_std, float clip,
                                      int first, int n, q15_t* out) noexcept {
  for (int i = first; i < n; ++i) {
    float v = (raw[i] - mean[i]) * inv_std[i];
    if (clip > 0.0f) v = v < -clip ? -clip : (v > clip ? clip : v);
    out[i] = Q::from_float(v);
  }
}

/// The input stage above for n values (raw, mean, inv_std: n floats; out: n int16).
template <class Q>
inline void normalize_quantize(const float* raw, const float* mean, const float* inv_std, float clip, int n,
                               q15_t* out) noexcept {
#if QUADFX_NORMALIZE_MVE
  const float32x4_t lo = vdupq_n_f32(-clip);
  const float32x4_t hi = vdupq_n_f32(clip);
  const float32x4_t half = vdupq_n_f32(0.5f);
  const float scale = static_cast<float>(1L << Q::kFracBits);
  auto quantize4 = [&](float32x4_t r, float32x4_t m, float32x4_t s) noexcept {
    float32x4_t v = vmulq_f32(vsubq_f32(r, m), s);
    if (clip > 0.0f) {
      v = vpselq_f32(lo, v, vcmpgtq_f32(lo, v));  // lo > v, not v < lo: VCMP's LT holds for a NaN
      v = vpselq_f32(hi, v, vcmpgtq_f32(v, hi));
    }
    const int32x4_t t = vcvtmq_s32_f32(vaddq_f32(vmulq_n_f32(v, scale), half));
    return vreinterpretq_s32_s16(vqmovnbq_s32(vdupq_n_s16(0), t));
  };
  int i = 0;
  for (; i + 4 <= n; i += 4)
    vstrhq_s32(out + i, quantize4(vld1q_f32(raw + i), vld1q_f32(mean + i), vld1q_f32(inv_std + i)));
  if (i < n) {  // the last 1 - 3 values: loads and store predicated to them (VCTP; the rest load 0)
    const mve_pred16_t live = vctp32q(static_cast<std::uint32_t>(n - i));
    vstrhq_p_s32(out + i,
                 quantize4(vldrwq_z_f32(raw + i, live), vldrwq_z_f32(mean + i, live), vldrwq_z_f32(inv_std + i, live)),
                 live);
  }
#else
  normalize_quantize_scalar<Q>(raw, mean, inv_std, clip, 0, n, out);
#endif
}

}  // namespace quadfx::kern
