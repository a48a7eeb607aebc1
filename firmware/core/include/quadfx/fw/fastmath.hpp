// sin and cos of one angle together, in float, for the core's kinematics and gait maths.
//
// Why: on the Cortex-M4 newlib's sinf/cosf are the fdlibm float routines, each with its own
// range reduction (__ieee754_rem_pio2f) and kernel: ~100 instructions a call, and the core
// called them ~90 times per policy tick. sin_cos() reduces once (Cody-Waite, pi/2 in two
// parts; exact products for |x| < 200) and evaluates newlib's own __kernel_sinf/__kernel_cosf
// polynomials (same coefficients), so results agree with sinf/cosf to about 1 ulp.
// The same source runs on x86 and ARM (no FMA contraction: -std=c++17 without GNU extensions),
// so host and target get the same bits, which libm never promised.
// Outside |x| < 200 (never the case for joint angles and phases) it falls back to std::sin/cos;
// NaN and +-inf give NaN like them.
#pragma once

#include <cmath>

namespace quadfx::fw {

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
  // newlib __kernel_sinf / __kernel_cosf coefficients.
  constexpr float S1 = -1.6666667163e-01f, S2 = 8.3333337680e-03f, S3 = -1.9841270114e-04f,
                  S4 = 2.7557314297e-06f, S5 = -2.5050759689e-08f, S6 = 1.5896910177e-10f;
  constexpr float C1 = 4.1666667908e-02f, C2 = -1.3888889225e-03f, C3 = 2.4801587642e-05f,
                  C4 = -2.7557314297e-07f, C5 = 2.0875723372e-09f, C6 = -1.1359647598e-11f;
  const float ps = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
  const float sr = r + r * z * (S1 + z * ps);
  const float pc = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
  const float cr = 1.0f - (0.5f * z - z * pc);
  switch (quadrant) {
    case 0: s = sr; c = cr; break;
    case 1: s = cr; c = -sr; break;
    case 2: s = -sr; c = -cr; break;
    default: s = -cr; c = sr; break;
  }
}

}  // namespace quadfx::fw
