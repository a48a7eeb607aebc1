// sin and cos of one angle together, and exp, in float, for the core's kinematics and gait
// maths.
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
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

namespace quadfx::fw {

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
inline float kernel_sin(float r, float z) noexcept {
  constexpr float S1 = -1.6666667163e-01f, S2 = 8.3333337680e-03f, S3 = -1.9841270114e-04f,
                  S4 = 2.7557314297e-06f, S5 = -2.5050759689e-08f, S6 = 1.5896910177e-10f;
  const float ps = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
  return r + r * z * (S1 + z * ps);
}
inline float kernel_cos(float z) noexcept {
  constexpr float C1 = 4.1666667908e-02f, C2 = -1.3888889225e-03f, C3 = 2.4801587642e-05f,
                  C4 = -2.7557314297e-07f, C5 = 2.0875723372e-09f, C6 = -1.1359647598e-11f;
  const float pc = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
  return 1.0f - (0.5f * z - z * pc);
}
}  // namespace detail

inline void sin_cos(float x, float& s, float& c) noexcept {
  if (!(std::fabs(x) < 200.0f)) {  // also NaN / inf
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  constexpr float kTwoOverPi = 6.3661980629e-01f;
  constexpr float kPio2Hi = 1.5707855225e+00f;  // first 17 bits of pi/2 (fdlibm pio2_1)
  constexpr float kPio2Lo = 1.0804334124e-05f;  // pi/2 - kPio2Hi (fdlibm pio2_1t)
  const float kf = static_cast<float>(static_cast<int>(x * kTwoOverPi + (x >= 0.0f ? 0.5f : -0.5f)));
  const int quadrant = static_cast<int>(kf) & 3;
  const float r = (x - kf * kPio2Hi) - kf * kPio2Lo;  // |r| <= ~pi/4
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

}  // namespace quadfx::fw
