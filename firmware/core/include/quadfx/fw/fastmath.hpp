// sin and cos of one angle together, sin of a phase, exp, atan2 and acos, in float, for the
// core's kinematics and gait maths.
//
// Why: on the Cortex-M4 newlib's sinf/cosf are the fdlibm float routines, each with its own
// range reduction (__ieee754_rem_pio2f) and kernel: ~100 instructions a call, and the core
// called them ~90 times per policy tick. sin_cos() reduces once (Cody-Waite, pi/2 in two
// parts; exact products for |x| < 200) and evaluates newlib's own __kernel_sinf/__kernel_cosf
// polynomials (same coefficients), so results agree with sinf/cosf to about 1 ulp.
// The same source runs on x86 and ARM; apart from GCC's FMA contraction on the ARM targets
// (see exp_f) it gives the same bits there, which libm never promised.
// Outside |x| < 200 (never the case for joint angles and phases) it falls back to std::sin/cos;
// NaN and +-inf give NaN like them.
// atan2_f / acos_f (the IK's angles) reduce the argument to |u| <= 1/2 and evaluate minimax
// polynomials fitted for this file; within 2 ulp of the exact values (libm's: ~1.5 / ~0.9).
#pragma once

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace quadfx::fw {

/// x held within [lo, hi]; a NaN passes through (the callers check finiteness where it matters).
inline float clampf(float x, float lo, float hi) noexcept { return x < lo ? lo : (x > hi ? hi : x); }
/// x, or `fallback` where x is NaN or infinite.
inline float finite_or(float x, float fallback) noexcept { return std::isfinite(x) ? x : fallback; }

namespace detail {
/// 1.5 * 2^23: for |v| < 2^22, v + kRoundShift rounds v to the nearest integer n (ties to
/// even) and holds n in its low mantissa bits; subtracting it again gives n exactly.
inline constexpr float kRoundShift = 12582912.0f;
/// n from such a sum (two's complement in the low 22 bits of the mantissa).
inline int rounded_int(float shifted) noexcept {
  std::uint32_t bits;
  std::memcpy(&bits, &shifted, sizeof bits);
  return static_cast<int>(bits - 0x4B400000u);  // the bits of kRoundShift
}

// newlib __kernel_sinf / __kernel_cosf coefficients, for |r| <= ~pi/4, z = r * r.
inline constexpr float kS1 = -1.6666667163e-01f, kS2 = 8.3333337680e-03f, kS3 = -1.9841270114e-04f,
                       kS4 = 2.7557314297e-06f, kS5 = -2.5050759689e-08f, kS6 = 1.5896910177e-10f;
inline constexpr float kC1 = 4.1666667908e-02f, kC2 = -1.3888889225e-03f, kC3 = 2.4801587642e-05f,
                       kC4 = -2.7557314297e-07f, kC5 = 2.0875723372e-09f, kC6 = -1.1359647598e-11f;
inline float kernel_sin(float r, float z) noexcept {
  const float ps = kS2 + z * (kS3 + z * (kS4 + z * (kS5 + z * kS6)));
  return r + r * z * (kS1 + z * ps);
}
inline float kernel_cos(float z) noexcept {
  const float pc = z * (kC1 + z * (kC2 + z * (kC3 + z * (kC4 + z * (kC5 + z * kC6)))));
  return 1.0f - (0.5f * z - z * pc);
}
inline constexpr float kTwoOverPi = 6.3661980629e-01f;
inline constexpr float kPio2_1 = 1.5707855225e+00f;   // first 17 bits of pi/2 (fdlibm pio2_1)
inline constexpr float kPio2_1t = 1.0804334124e-05f;  // pi/2 - kPio2_1 (fdlibm pio2_1t)
}  // namespace detail

inline void sin_cos(float x, float& s, float& c) noexcept {
  if (!(std::fabs(x) < 200.0f)) {  // also NaN / inf
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  using detail::kTwoOverPi, detail::kPio2_1, detail::kPio2_1t;
  const float kf = static_cast<float>(static_cast<int>(x * kTwoOverPi + (x >= 0.0f ? 0.5f : -0.5f)));
  const int quadrant = static_cast<int>(kf) & 3;
  const float r = (x - kf * kPio2_1) - kf * kPio2_1t;  // |r| <= ~pi/4
  const float z = r * r;
  const float sr = detail::kernel_sin(r, z);
  const float cr = detail::kernel_cos(z);
  switch (quadrant) {
    case 0: s = sr; c = cr; break;
    case 1: s = cr; c = -sr; break;
    case 2: s = -sr; c = -cr; break;
    default: s = -cr; c = sr; break;
  }
}

/// sin(2 pi t) for a phase t in cycles (|t| < 2^20; the gait phases are in [0, 1)), within
/// 2 ulp of the exact value (tested): the phase observation entries. Cheaper than sin_cos(2 pi t)
/// (~30 instructions against ~70 on the Cortex-M4) and more accurate: the quarter turns are
/// split off exactly in turns (4t and 4t - q are exact in float), so there is no rounded 2 pi t
/// and no Cody-Waite step, and only the one polynomial the quadrant needs is evaluated.
/// It differs from sin_cos(2 pi t)'s sine by about an ulp of 2 pi t (that one rounds 2 pi t).
/// Outside |t| < 2^20 it falls back to std::sin; NaN and +-inf give NaN.
inline float sin_turns(float t) noexcept {
  if (!(std::fabs(t) < 1048576.0f)) return std::sin(6.28318530717958647692f * t);
  const float t4 = 4.0f * t;  // exact
  const float shifted = t4 + detail::kRoundShift;
  const float qf = shifted - detail::kRoundShift;  // nearest integer to 4t, exact
  const int quadrant = detail::rounded_int(shifted) & 3;
  const float r = (t4 - qf) * 1.57079632679489661923f;  // t4 - qf exact, in [-1/2, 1/2]
  const float z = r * r;
  switch (quadrant) {
    case 0: return detail::kernel_sin(r, z);
    case 1: return detail::kernel_cos(z);
    case 2: return -detail::kernel_sin(r, z);
    default: return -detail::kernel_cos(z);
  }
}

/// e^x for |x| <= 87 (the contact schedule's logistic), within 2 ulp of the exact value, the
/// same source on host and target (no libm). Note: GCC contracts a * b + c into VFMA on the
/// Cortex-M4F/M7 (its default -ffp-contract=fast holds in C++ even with -std=c++17), x86-64
/// without -mfma cannot; so here, as in sin_cos, target and host bits may differ by an ulp.
/// ~30 instructions on the Cortex-M4 against ~100 for newlib's expf (and ~120 for tanhf).
/// x = k ln2 + r, k = round(x / ln2), r by Cody-Waite (ln2 in two parts, the first with
/// 9 trailing zero bits so k * kLn2Hi is exact), |r| <= ln2 / 2; e^r by its Taylor series to
/// r^7 (truncation below 6e-9 relative, 0.05 ulp); 2^k put into the exponent bits.
/// Outside |x| <= 87 it falls back to std::exp; NaN gives NaN.
inline float exp_f(float x) noexcept {
  if (!(std::fabs(x) <= 87.0f)) return std::exp(x);
  constexpr float kLog2e = 1.44269504088896341f;
  constexpr float kLn2Hi = 6.93145751953125e-01f;   // 0x3F317200
  constexpr float kLn2Lo = 1.42860682030941723e-06f; // ln 2 - kLn2Hi
  // Round to nearest by adding 1.5 * 2^23: the sum's low mantissa bits are then k itself.
  const float t = x * kLog2e + detail::kRoundShift;
  const float kf = t - detail::kRoundShift;  // exact
  const int k = detail::rounded_int(t);
  const float r = (x - kf * kLn2Hi) - kf * kLn2Lo;
  constexpr float c2 = 1.0f / 2.0f, c3 = 1.0f / 6.0f, c4 = 1.0f / 24.0f, c5 = 1.0f / 120.0f,
                  c6 = 1.0f / 720.0f, c7 = 1.0f / 5040.0f;
  const float p = 1.0f + r * (1.0f + r * (c2 + r * (c3 + r * (c4 + r * (c5 + r * (c6 + r * c7))))));
  const std::uint32_t bits = static_cast<std::uint32_t>(k + 127) << 23;  // 2^k, |k| <= 126
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

namespace detail {
// pi/4, pi/2, pi as the nearest float plus the (negative) rest: (hi - r) + lo keeps the rest.
inline constexpr float kPio4Hi = 7.853981853e-01f, kPio4Lo = -2.185569414e-08f;
inline constexpr float kPio2Hi = 1.570796371e+00f, kPio2Lo = -4.371138829e-08f;
inline constexpr float kPiHi = 3.141592741e+00f, kPiLo = -8.742277657e-08f;

// Both kernels are minimax polynomials fitted for this file (firmware/core/tools/
// fit_fastmath.py: Remez exchange on the relative error, in double, then the coefficients
// rounded to float and the error re-checked):
// atan(u) ~ u + u^3 P(u^2) for |u| <= 1/2, P of degree 5, relative error <= 4.4e-9;
// asin(s) ~ s + s^3 Q(s^2) for |s| <= 1/2, Q of degree 5, relative error <= 1.1e-9
// (0.07 and 0.02 ulp: the float rounding of the evaluation dominates).
inline float atan_kernel(float u) noexcept {
  constexpr float A0 = -3.333332837e-01f, A1 = 1.999948919e-01f, A2 = -1.427207887e-01f,
                  A3 = 1.094098315e-01f, A4 = -7.984064519e-02f, A5 = 3.872327134e-02f;
  const float z = u * u;
  return u + u * z * (A0 + z * (A1 + z * (A2 + z * (A3 + z * (A4 + z * A5)))));
}
/// z = s * s (given: acos_f has it exactly).
inline float asin_kernel(float s, float z) noexcept {
  constexpr float B0 = 1.666665971e-01f, B1 = 7.500503957e-02f, B2 = 4.451695457e-02f,
                  B3 = 3.180772439e-02f, B4 = 1.443858631e-02f, B5 = 3.751647845e-02f;
  return s + s * z * (B0 + z * (B1 + z * (B2 + z * (B3 + z * (B4 + z * B5)))));
}
}  // namespace detail

/// atan2(y, x) in (-pi, pi], within 2 ulp of the exact value over finite inputs (tested on
/// dense grids against the double atan2; signed zeros as atan2: atan2(+-0, -0) = +-pi), the
/// same source on host and target. ~55 instructions a call on the Cortex-M4 against ~105 for
/// newlib's atan2f (measured in QEMU). Reduction: r = atan(min / max) of |x|, |y| in [0, pi/4], for
/// min / max > 1/2 as pi/4 + atan((min - max) / (min + max)) (one division either way;
/// min - max exact there), so the kernel sees |u| <= 1/2; then pi/2 - r if |y| > |x|,
/// pi - r if x < 0, and the sign of y. Infinities and NaN fall back to std::atan2 (NaN gives NaN).
inline float atan2_f(float y, float x) noexcept {
  float ax = std::fabs(x), ay = std::fabs(y);
  if (!(ax <= FLT_MAX && ay <= FLT_MAX)) return std::atan2(y, x);
  const bool steep = ay > ax;
  float mn = steep ? ax : ay, mx = steep ? ay : ax;
  float r;
  if (mn + mn > mx) {  // 1/2 < min / max <= 1 (2 min exact, also subnormal): min - max exact
    if (mx > 1e38f) {  // min + max would overflow; min > max / 2 is far from subnormal
      mn *= 0.25f;
      mx *= 0.25f;
    }
    r = detail::kPio4Hi + (detail::atan_kernel((mn - mx) / (mn + mx)) + detail::kPio4Lo);
  } else {
    r = mx > 0.0f ? detail::atan_kernel(mn / mx) : 0.0f;  // both zero: 0 (then the octant)
  }
  if (steep) r = (detail::kPio2Hi - r) + detail::kPio2Lo;
  if (std::signbit(x)) r = (detail::kPiHi - r) + detail::kPiLo;
  return std::copysign(r, y);
}

/// acos(x) in [0, pi] for |x| <= 1, within 2 ulp of the exact value (tested on dense grids
/// against the double acos), acos_f(1) = 0, acos_f(-1) = pi (as a float), the same source on
/// host and target. ~35 instructions a call on the Cortex-M4 against ~60 for newlib's acosf.
/// |x| <= 1/2: pi/2 - asin(x); |x| > 1/2: with z = (1 - |x|) / 2 (exact), acos(|x|) =
/// 2 asin(sqrt(z)), and pi minus that for x < 0. |x| > 1 and NaN fall back to std::acos (NaN).
inline float acos_f(float x) noexcept {
  const float ax = std::fabs(x);
  if (!(ax <= 1.0f)) return std::acos(x);
  if (ax <= 0.5f) return detail::kPio2Hi - (detail::asin_kernel(x, x * x) - detail::kPio2Lo);
  const float z = 0.5f * (1.0f - ax);  // 1 - ax exact for ax in [1/2, 1]
  const float a = 2.0f * detail::asin_kernel(std::sqrt(z), z);
  return x > 0.0f ? a : (detail::kPiHi - a) + detail::kPiLo;
}

}  // namespace quadfx::fw
