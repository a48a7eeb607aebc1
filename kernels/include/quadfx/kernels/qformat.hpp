// Q formats, saturation, rounding and requantisation: the integer rules every kernel follows.
//
// Conventions (the contract; codegen and the kernels rely on each line):
// - Activations and states are int16 (q15_t). A tensor "in Q<I,F>" stores value = raw * 2^-F,
//   I + F = 15 (I integer bits, F fraction bits, plus the sign bit).
// - Weights are int8 (q7_t) or int16 with a per-output-channel scale chosen by codegen.
// - Accumulators are exact integers (int64 where no bound proves int32 enough).
// - Rounding rule, everywhere: ROUND HALF UP (towards +infinity):
//       rounding_rshift(x, n) = floor((x + 2^(n-1)) / 2^n)       for n >= 1,  x for n == 0.
//   -2.5 -> -2, -1.5 -> -1, 1.5 -> 2, 2.5 -> 3. It is one add and one arithmetic shift.
// - Saturation: sat16(x) = min(max(x, -32768), 32767).
// - Requantisation of an accumulator to int16 (Requant {multiplier m, shift s}):
//       requantize(acc, {m, s}) = sat16( rounding_rshift(acc * m, 31 + s) )
//   computed EXACTLY (the product acc * m is formed without overflow for every int64 acc),
//   with m in [2^30, 2^31) and s in [-30, 31] (so the total shift 31 + s is in [1, 62]).
//   It represents the real factor m * 2^-(31 + s); make_requant() picks (m, s) for a factor.
#pragma once

#include <cstddef>
#include <cstdint>

/// Version of the kernels' integer contract (packed weight layout, requantisation, activation
/// tables, LSTM formats, bias type). Generated code checks it; bump it whenever any of these
/// changes. 2: Dense biases are int64 (were int32).
#define QUADFX_KERNELS_VERSION 2

namespace quadfx::kern {

using q7_t = std::int8_t;
using q15_t = std::int16_t;

/// A Q format in the type: Q<3, 12> is int16 with 3 integer bits and 12 fraction bits
/// (range [-8, 8), LSB 2^-12).
template <int IntBits, int FracBits>
struct Q {
  static_assert(IntBits >= 0 && FracBits >= 0 && IntBits + FracBits == 15,
                "int16 Q formats have IntBits + FracBits == 15");
  static constexpr int kIntBits = IntBits;
  static constexpr int kFracBits = FracBits;
  static constexpr float kScale = 1.0f / static_cast<float>(1L << FracBits);  // value of 1 LSB
  static constexpr float to_float(q15_t raw) noexcept { return static_cast<float>(raw) * kScale; }
  /// Round half up and saturate (host/offline helper; also fine on the board).
  static constexpr q15_t from_float(float v) noexcept {
    const float scaled = v * static_cast<float>(1L << FracBits);
    if (!(scaled < 32767.0f)) return scaled != scaled ? q15_t{0} : q15_t{32767};  // NaN -> 0
    if (scaled <= -32768.0f) return q15_t{-32768};
    const float shifted = scaled + 0.5f;
    auto t = static_cast<std::int32_t>(shifted);  // truncates towards zero
    if (static_cast<float>(t) > shifted) --t;     // floor
    return static_cast<q15_t>(t > 32767 ? 32767 : t);
  }
};

using Q0_15 = Q<0, 15>;  // (-1, 1): sigmoid/tanh outputs, LSTM hidden state h
using Q3_12 = Q<3, 12>;  // [-8, 8): tanh/sigmoid inputs, LSTM gate pre-activations
using Q4_11 = Q<4, 11>;  // [-16, 16): LSTM cell state c

constexpr q15_t sat16(std::int32_t x) noexcept {
#if defined(__ARM_FEATURE_SAT) && __ARM_FEATURE_SAT
  // One SSAT (GCC does not find it for the comparisons below); the same integer.
  if (!__builtin_is_constant_evaluated()) return static_cast<q15_t>(__builtin_arm_ssat(x, 16));
#endif
  return static_cast<q15_t>(x > 32767 ? 32767 : (x < -32768 ? -32768 : x));
}
constexpr q15_t sat16(std::int64_t x) noexcept {
  return static_cast<q15_t>(x > 32767 ? 32767 : (x < -32768 ? -32768 : x));
}

/// Saturating int16 add.
constexpr q15_t add_sat16(q15_t a, q15_t b) noexcept {
  return sat16(static_cast<std::int32_t>(a) + static_cast<std::int32_t>(b));
}

/// Round half up right shift (see the header comment). n in [0, 31]; x + 2^(n-1) must not
/// overflow int32.
constexpr std::int32_t rounding_rshift(std::int32_t x, int n) noexcept {
  return n <= 0 ? x : ((x + (std::int32_t{1} << (n - 1))) >> n);
}
/// Same rule on int64. n in [0, 62]; x + 2^(n-1) must not overflow int64.
constexpr std::int64_t rounding_rshift(std::int64_t x, int n) noexcept {
  return n <= 0 ? x : ((x + (std::int64_t{1} << (n - 1))) >> n);
}

/// Saturating left shift of an int16 by n in [0, 15] (format conversion to fewer fraction
/// bits goes the other way: rounding_rshift then sat16).
constexpr q15_t shl_sat16(q15_t x, int n) noexcept {
  return sat16(static_cast<std::int32_t>(x) * (std::int32_t{1} << n));
}

/// Convert an int16 from FromFrac fraction bits to ToFrac fraction bits: round half up when
/// bits are dropped, saturate when bits are added.
template <int FromFrac, int ToFrac>
constexpr q15_t convert_q(q15_t x) noexcept {
  if constexpr (FromFrac > ToFrac) {
    return sat16(rounding_rshift(static_cast<std::int32_t>(x), FromFrac - ToFrac));
  } else {
    return shl_sat16(x, ToFrac - FromFrac);
  }
}

/// Requantisation constants (per output channel), computed offline by make_requant().
struct Requant {
  std::int32_t multiplier;  // m in [2^30, 2^31) (smaller only for factors < 2^-31; 0 -> out 0)
  std::int32_t shift;       // s in [-30, 31]; real factor = m * 2^-(31 + s)
};

/// Exact requantisation: sat16(rounding_rshift(acc * m, 31 + s)), see the header comment.
/// For total shift T = 31 + s >= 32 (real factor < 2^-1, the usual case) with
/// acc = a1 * 2^32 + a0 (a0 unsigned 32-bit), Y = a1 * m + floor(a0 * m / 2^32) is exactly
/// floor(acc * m / 2^32), and floor((acc * m + 2^(T-1)) / 2^T) = floor((Y + 2^(T-33)) / 2^(T-32))
/// for T > 32 (Y + [bit 31 of a0 * m] for T = 32): one unsigned and one signed 32x32->64
/// multiply, no 96-bit intermediate.
/// T < 32 takes a general (slower) exact path. Same integer for every acc on every target.
/// Fast path (the usual case: T > 32 and acc in int32): with t = T - 32 >= 1,
/// floor((acc * m + 2^(T-1)) / 2^T) = floor((floor(acc * m / 2^32) + 2^(t-1)) / 2^t): one
/// 32x32 multiply-high (SMMLA adds the rounding term), one shift, one saturation. Exact:
/// |acc * m| <= 2^62, so |floor(acc * m / 2^32)| <= 2^30 and adding 2^(t-1) <= 2^29 fits int32.
inline q15_t requantize(std::int64_t acc, Requant r) noexcept {
  const int total = 31 + r.shift;  // in [1, 62]
  const auto acc32 = static_cast<std::int32_t>(acc);
  const int t = r.shift - 1;  // total - 32
  if (t > 0 && static_cast<std::int32_t>(acc >> 32) == (acc32 >> 31)) {  // t in [1, 30], acc in int32
    const std::int32_t rnd = std::int32_t{1} << (t - 1);
#if defined(__ARM_FEATURE_DSP) && __ARM_FEATURE_DSP
    std::int32_t y;
    __asm__("smmla %0, %1, %2, %3" : "=r"(y) : "r"(acc32), "r"(r.multiplier), "r"(rnd));
    return static_cast<q15_t>(__builtin_arm_ssat(y >> t, 16));
#else
    const auto y = static_cast<std::int32_t>((static_cast<std::int64_t>(acc32) * r.multiplier) >> 32) + rnd;
    return sat16(static_cast<std::int64_t>(y >> t));
#endif
  }
  const std::int64_t m = r.multiplier;
  if (total >= 32) {
    // Y = floor(acc * m / 2^32) exactly, frac = (acc * m) mod 2^32.
    const auto a0 = static_cast<std::uint32_t>(static_cast<std::uint64_t>(acc));
    const auto a1 = static_cast<std::int32_t>(acc >> 32);
#if defined(__ARM_ARCH_7EM__) || defined(__ARM_ARCH_7M__)
    // Cortex-M: one UMULL, one SMLAL, then the shift done on 32-bit halves (same integers).
    std::uint32_t plo, ylo;
    std::int32_t yhi = 0;
    __asm__("umull %0, %1, %2, %3" : "=&r"(plo), "=&r"(ylo) : "r"(a0), "r"(r.multiplier));
    __asm__("smlal %0, %1, %2, %3" : "+r"(ylo), "+r"(yhi) : "r"(a1), "r"(r.multiplier));
    if (t == 0) {  // Y + bit 31 of the fraction
      const std::uint32_t add = plo >> 31;
      const std::uint32_t lo = ylo + add;
      const std::int32_t hi = yhi + static_cast<std::int32_t>(lo < add);
      if (hi != (static_cast<std::int32_t>(lo) >> 31)) return hi < 0 ? q15_t{-32768} : q15_t{32767};
      return static_cast<q15_t>(__builtin_arm_ssat(static_cast<std::int32_t>(lo), 16));
    }
    // (Y + 2^(t-1)) >> t, |Y| < 2^62 so the add cannot overflow
    const std::uint32_t rnd = std::uint32_t{1} << (t - 1);
    const std::uint32_t zlo = ylo + rnd;
    const std::int32_t zhi = yhi + static_cast<std::int32_t>(zlo < rnd);
    const auto lo = static_cast<std::int32_t>((zlo >> t) | (static_cast<std::uint32_t>(zhi) << (32 - t)));
    const std::int32_t hi = zhi >> t;
    if (hi != (lo >> 31)) return hi < 0 ? q15_t{-32768} : q15_t{32767};
    return static_cast<q15_t>(__builtin_arm_ssat(lo, 16));
#else
    const std::uint64_t low = static_cast<std::uint64_t>(a0) * static_cast<std::uint32_t>(r.multiplier);
    const std::int64_t y = static_cast<std::int64_t>(a1) * m + static_cast<std::int64_t>(low >> 32);
    if (t == 0) return sat16(y + static_cast<std::int64_t>((low >> 31) & 1u));
    // floor((Y * 2^32 + frac + 2^(T-1)) / 2^T) = floor((Y + 2^(t-1)) / 2^t) since frac < 2^32.
    return sat16((y + (std::int32_t{1} << (t - 1))) >> t);
#endif
  }
  // total in [1, 31]: acc * m = hi * 2^32 + lo * m, hi = acc >> 32 (|hi| <= 2^31), lo < 2^32.
  const std::int64_t hi = acc >> 32;
  const std::uint64_t lo = static_cast<std::uint64_t>(acc) & 0xffffffffu;
  const std::uint64_t plo = lo * static_cast<std::uint64_t>(m);  // < 2^63
  // value = H * 2^32 + L with L in [0, 2^32); add the rounding term 2^(total-1) < 2^31 to L.
  std::int64_t H = hi * m + static_cast<std::int64_t>(plo >> 32);
  std::uint64_t L = (plo & 0xffffffffu) + (std::uint64_t{1} << (total - 1));
  H += static_cast<std::int64_t>(L >> 32);
  L &= 0xffffffffu;
  // result = H * 2^(32-total) + (L >> total); saturate before shifting H up.
  const int up = 32 - total;
  if (H > (std::int64_t{1} << (47 - up))) return q15_t{32767};
  if (H < -(std::int64_t{1} << (47 - up))) return q15_t{-32768};
  return sat16(H * (std::int64_t{1} << up) + static_cast<std::int64_t>(L >> total));
}

/// Real factor a Requant stands for (tests, reports).
inline double requant_scale(Requant r) noexcept {
  double v = static_cast<double>(r.multiplier);
  int total = 31 + r.shift;
  while (total > 0) { v *= 0.5; --total; }
  while (total < 0) { v *= 2.0; ++total; }
  return v;
}

/// Offline helper (codegen, tests): (m, s) with m * 2^-(31+s) == real_scale to 31 bits.
/// The multiplier is rounded to nearest (a rounded 2^31 is renormalised). Factors below 2^-31
/// keep s = 31 and a multiplier below 2^30 (0 when the factor is below 2^-62); factors at or
/// above 2^30 (and +infinity) are clamped. real_scale <= 0 or NaN gives {0, 0}, and so does
/// a factor below 2^-63 (every multiplier would shift out). The normalisation loops below run
/// at most 64 times and every shift is below 32.
inline Requant make_requant(double real_scale) noexcept {
  if (!(real_scale > 0.0)) return Requant{0, 0};
  constexpr double kTwo30 = 1073741824.0;                  // 2^30
  constexpr double kTwoM63 = 1.0 / 9223372036854775808.0;  // 2^-63
  if (!(real_scale < kTwo30)) return Requant{2147483647, -30};
  if (real_scale < kTwoM63) return Requant{0, 0};
  // real_scale = f * 2^e with f in [0.5, 1): m = round(f * 2^31), 31 + s = 31 - e -> s = -e.
  int e = 0;
  double f = real_scale;
  while (f >= 1.0) { f *= 0.5; ++e; }
  while (f < 0.5) { f *= 2.0; --e; }
  double mf = f * 2147483648.0;  // [2^30, 2^31)
  auto m = static_cast<std::int64_t>(mf + 0.5);
  if (m >= (std::int64_t{1} << 31)) { m >>= 1; ++e; }
  int s = -e;
  if (s > 31) {  // tiny factor: 31 + s capped at 62, reduce the multiplier instead
    m >>= (s - 31);
    s = 31;
    if (m == 0) return Requant{0, 0};
  }
  if (s < -30) { s = -30; m = (std::int64_t{1} << 31) - 1; }  // clamp huge factors
  return Requant{static_cast<std::int32_t>(m), static_cast<std::int32_t>(s)};
}

}  // namespace quadfx::kern
