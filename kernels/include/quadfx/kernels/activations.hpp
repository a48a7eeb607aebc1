// int16 activations by table + linear interpolation: tanh, sigmoid, ELU; and ReLU.
//
// Formats (explicit in every name):
//   tanh_q15(x)      x in Q3.12 ([-8, 8)), result in Q0.15. Odd symmetry, table on [0, 8].
//   sigmoid_q15(x)   x in Q3.12, result in Q0.15 (sigmoid(-x) = 1 - sigmoid(x)).
//   tanh_q15_from<F>(x), sigmoid_q15_from<F>(x)   x in Q(15-F).F for F in [12, 15] (inside the
//                    tables' [-8, 8]), result in Q0.15: the same tables interpolated on the
//                    input's F - 6 fraction bits below the 1/64 step; F = 12 is tanh_q15 / sigmoid_q15.
//   elu_q<F>(x)      x and result in Q(15-F).F (alpha = 1): x for x > 0, exp(x) - 1 otherwise;
//                    table of exp(t) - 1 on [-16, 0].
//   relu_q(x)        any format, max(x, 0).
// Tables (constexpr-computed below in double precision and rounded half up to Q0.15, so the
// host and ARM compilers produce the same integers; the golden-vector tests check it):
//   tanh:    513 entries, step 1/64 on [0, 8], + 1 guard  (1028 bytes of flash)
//   sigmoid: 513 entries, step 1/64 on [0, 8], + 1 guard  (1028 bytes)
//   expm1:   1025 entries, step 1/64 on [-16, 0], + 1 guard (2052 bytes)
// Interpolation: y = T[i] + rounding_rshift((T[i+1] - T[i]) * frac, fracbits).
// Maximum error against the exact function of the exact input (checked exhaustively over all
// 65536 inputs by tests/kernels):
//   tanh_q15 <= 2 LSB of Q0.15 (6.1e-5), sigmoid_q15 <= 1 LSB (3.1e-5);
//   elu_q<F> <= 1 LSB of the output format for F <= 12, <= 3 LSB for F in 13..15.
//   (measured: tanh 1.52, sigmoid 0.98, ELU F=12 0.69, F=15 1.60 LSB)
//   tanh_q15_from<F> / sigmoid_q15_from<F> for F = 13..15 keep the tanh / sigmoid bounds
//   (measured: tanh 1.52 / 1.53 / 1.53, sigmoid 1.00 / 1.00 / 0.98 LSB; rounding a Q0.15 input to
//   Q3.12 first and calling tanh_q15 would give 5.1 LSB)
// (Interpolation error bound h^2/8 * max|f''|: tanh 0.77 LSB, sigmoid 0.1 LSB, expm1 1 LSB of
// Q0.15, plus two roundings of 0.5 LSB.)
#pragma once

#include <cstdint>
#include <type_traits>

#include "quadfx/kernels/qformat.hpp"

#if defined(__ARM_FEATURE_DSP) && __ARM_FEATURE_DSP && !defined(QUADFX_KERNELS_PORTABLE)
#include <arm_acle.h>
#endif
#if defined(__ARM_FEATURE_MVE) && (__ARM_FEATURE_MVE & 1) && !defined(QUADFX_KERNELS_PORTABLE) && \
    !defined(QUADFX_KERNELS_NO_MVE)
#include <arm_mve.h>
#endif

namespace quadfx::kern {

namespace detail {

// ---- constexpr double maths for the tables (IEEE double, evaluated by the compiler) ----
constexpr double kLn2 = 0.693147180559945309417232121458176568;

constexpr double cexp(double x) noexcept {
  // exp(x) = 2^n * exp(r), r = x - n ln2, |r| <= ln2 / 2; Taylor series to 1e-17.
  const double nf = x / kLn2;
  long n = static_cast<long>(nf >= 0 ? nf + 0.5 : nf - 0.5);
  const double r = x - static_cast<double>(n) * kLn2;
  double term = 1.0, sum = 1.0;
  for (int k = 1; k < 24; ++k) {
    term *= r / k;
    sum += term;
  }
  while (n > 0) { sum *= 2.0; --n; }
  while (n < 0) { sum *= 0.5; ++n; }
  return sum;
}

/// Round half up to an int16 in Q0.15, saturating at [-32768, 32767].
constexpr q15_t to_q15_round(double v) noexcept {
  const double s = v * 32768.0 + 0.5;
  if (s >= 32767.0) return 32767;
  if (s <= -32768.0) return -32768;
  long t = static_cast<long>(s);
  if (static_cast<double>(t) > s) --t;  // floor
  return static_cast<q15_t>(t);
}

template <int N>
struct Table {
  q15_t v[N];
};

// Each table ends with one guard entry, a copy of its last point: interpolating at the last
// point (fraction 0) then reads a zero difference instead of taking a branch.
constexpr Table<514> make_tanh_table() noexcept {
  Table<514> t{};
  for (int i = 0; i < 513; ++i) {
    const double x = i / 64.0;
    const double e = cexp(-2.0 * x);
    t.v[i] = to_q15_round((1.0 - e) / (1.0 + e));
  }
  t.v[513] = t.v[512];
  return t;
}
constexpr Table<514> make_sigmoid_table() noexcept {
  Table<514> t{};
  for (int i = 0; i < 513; ++i) t.v[i] = to_q15_round(1.0 / (1.0 + cexp(-(i / 64.0))));
  t.v[513] = t.v[512];
  return t;
}
constexpr Table<1026> make_expm1_table() noexcept {
  Table<1026> t{};
  for (int i = 0; i < 1025; ++i) t.v[i] = to_q15_round(cexp(-(i / 64.0)) - 1.0);
  t.v[1025] = t.v[1024];
  return t;
}

inline constexpr Table<514> kTanhTable = make_tanh_table();
inline constexpr Table<514> kSigmoidTable = make_sigmoid_table();
inline constexpr Table<1026> kExpm1Table = make_expm1_table();

/// Interpolate table T (N entries, the last a guard copy) at position (i + f / 2^fb).
template <int N>
constexpr std::int32_t interp(const Table<N>& t, std::int32_t i, std::int32_t f, int fb) noexcept {
  if (i >= N - 2) return t.v[N - 2];
  const std::int32_t a = t.v[i];
  const std::int32_t d = static_cast<std::int32_t>(t.v[i + 1]) - a;
  return a + rounding_rshift(d * f, fb);
}

}  // namespace detail

namespace detail {
/// |x| in Q(15-F).F (a in [0, 32768]) on a table of step 1/64 over [0, 8]: index a >> (F - 6)
/// (at most 512, the last point, whose guard entry gives a zero difference: no branch),
/// interpolated on the rest; the same integers as interp().
template <int InFrac, int N>
constexpr std::int32_t interp_abs(const Table<N>& t, std::int32_t a) noexcept {
  static_assert(InFrac >= 12 && InFrac <= 15, "tanh/sigmoid inputs in Q3.12 .. Q0.15 (the tables cover [-8, 8])");
  static_assert(N == 514, "tanh/sigmoid tables: 513 points and the guard");
  constexpr int fb = InFrac - 6;
  const std::int32_t i = a >> fb;
  const std::int32_t lo = t.v[i];
  return lo + (((t.v[i + 1] - lo) * (a & ((std::int32_t{1} << fb) - 1)) + (std::int32_t{1} << (fb - 1))) >> fb);
}
}  // namespace detail

#if defined(__ARM_FEATURE_DSP) && __ARM_FEATURE_DSP && !defined(QUADFX_KERNELS_PORTABLE)
#define QUADFX_ACTIVATIONS_DSP 1
namespace detail {
/// The tanh / sigmoid tables as (T[i], T[i+1] - T[i]) pairs, one word per point (low half
/// T[i], high half the difference, at most 512 in magnitude): the DSP path reads a point and
/// its difference with one load (2,052 bytes each).
template <int N>
struct PairTable {
  std::uint32_t v[N - 1];
};
template <int N>
constexpr PairTable<N> make_pair_table(const Table<N>& t) noexcept {
  PairTable<N> p{};
  for (int i = 0; i + 1 < N; ++i) {
    const std::int32_t d = static_cast<std::int32_t>(t.v[i + 1]) - t.v[i];
    p.v[i] = static_cast<std::uint16_t>(t.v[i]) | (static_cast<std::uint32_t>(static_cast<std::uint16_t>(d)) << 16);
  }
  return p;
}
inline constexpr PairTable<514> kTanhPairs = make_pair_table(kTanhTable);
inline constexpr PairTable<514> kSigmoidPairs = make_pair_table(kSigmoidTable);
}  // namespace detail

/// tanh_q15_from<F> (Sigmoid = false) / sigmoid_q15_from<F> (true) of x (an int16 value), the
/// same integers: the point and its difference by one load of the pair table, the difference
/// times the fraction plus the rounding term by one SMLATB, the point added back.
template <bool Sigmoid, int InFrac>
inline std::int32_t table_q15_dsp(std::int32_t x) noexcept {
  static_assert(InFrac >= 12 && InFrac <= 15, "tanh/sigmoid inputs in Q3.12 .. Q0.15");
  constexpr int fb = InFrac - 6;
  const std::int32_t a = x < 0 ? -x : x;
  const std::uint32_t e = (Sigmoid ? detail::kSigmoidPairs : detail::kTanhPairs).v[a >> fb];
  const std::int32_t y = static_cast<std::int16_t>(e) +
                         (__smlatb(static_cast<std::int32_t>(e), a & ((1 << fb) - 1), 1 << (fb - 1)) >> fb);
  return x < 0 ? (Sigmoid ? 32768 - y : -y) : y;
}
#else
#define QUADFX_ACTIVATIONS_DSP 0
#endif

/// tanh: Q(15-F).F in (F in [12, 15]), Q0.15 out.
template <int InFrac>
constexpr q15_t tanh_q15_from(q15_t x) noexcept {
  const std::int32_t a = x < 0 ? -static_cast<std::int32_t>(x) : x;
  const std::int32_t y = detail::interp_abs<InFrac>(detail::kTanhTable, a);
  return static_cast<q15_t>(x < 0 ? -y : y);
}

/// sigmoid: Q(15-F).F in (F in [12, 15]), Q0.15 out (saturates at 32767 for x >= ~7.6).
template <int InFrac>
constexpr q15_t sigmoid_q15_from(q15_t x) noexcept {
  const std::int32_t a = x < 0 ? -static_cast<std::int32_t>(x) : x;
  const std::int32_t y = detail::interp_abs<InFrac>(detail::kSigmoidTable, a);
  return static_cast<q15_t>(x < 0 ? 32768 - y : y);
}

#if defined(__ARM_FEATURE_MVE) && (__ARM_FEATURE_MVE & 1) && !defined(QUADFX_KERNELS_PORTABLE) && \
    !defined(QUADFX_KERNELS_NO_MVE)
#define QUADFX_ACTIVATIONS_MVE 1
/// MVE: 8 lanes of tanh_q15 / sigmoid_q15 (Q3.12 in, Q0.15 out), the same integers: |x| as an
/// unsigned 16-bit lane (|-32768| = 32768), the table pair by two gathers, the difference times
/// the 6 fraction bits in 16 bits (the tables rise by at most 512 per step: d f + 32 < 2^15),
/// then the sign. Sigmoid = true: sigmoid, false: tanh.
template <bool Sigmoid>
inline int16x8_t table_q15_mve(int16x8_t x) noexcept {
  const auto& t = Sigmoid ? detail::kSigmoidTable : detail::kTanhTable;
  const mve_pred16_t neg = vcmpltq_n_s16(x, 0);
  const uint16x8_t a = vreinterpretq_u16_s16(vabsq_s16(x));  // VABS wraps: |-32768| = 32768 as u16
  const uint16x8_t i = vshrq_n_u16(a, 6);
  const int16x8_t f = vreinterpretq_s16_u16(vandq_u16(a, vdupq_n_u16(63)));
  const int16x8_t lo = vldrhq_gather_shifted_offset_s16(t.v, i);
  const int16x8_t hi = vldrhq_gather_shifted_offset_s16(t.v + 1, i);
  // (hi - lo) f + 32 stays below 2^15 (steps of at most 512, f < 64), so VRSHR is the add and shift.
  const int16x8_t y = vaddq_s16(lo, vrshrq_n_s16(vmulq_s16(vsubq_s16(hi, lo), f), 6));
  const int16x8_t yneg = Sigmoid ? vsubq_s16(vdupq_n_s16(-32768), y) : vnegq_s16(y);  // 32768 - y wraps right
  return vpselq_s16(yneg, y, neg);
}
#else
#define QUADFX_ACTIVATIONS_MVE 0
#endif

/// tanh: Q3.12 in, Q0.15 out.
constexpr q15_t tanh_q15(q15_t x_q3_12) noexcept { return tanh_q15_from<12>(x_q3_12); }

/// sigmoid: Q3.12 in, Q0.15 out (saturates at 32767 for x >= ~7.6).
constexpr q15_t sigmoid_q15(q15_t x_q3_12) noexcept { return sigmoid_q15_from<12>(x_q3_12); }

/// ELU (alpha = 1) on Q(15-F).F, result in the same format.
template <int FracBits>
constexpr q15_t elu_q(q15_t x) noexcept {
  static_assert(FracBits >= 0 && FracBits <= 15, "ELU fraction bits in [0, 15]");
  if (x > 0) return x;
  const std::int32_t u = -static_cast<std::int32_t>(x);  // [0, 32768], units 2^-F
  std::int32_t y = 0;                                       // Q0.15, in [-32768, 0]
  if constexpr (FracBits >= 6) {
    constexpr int fb = FracBits - 6;
    y = detail::interp(detail::kExpm1Table, u >> fb, u & ((std::int32_t{1} << fb) - 1), fb);
  } else {
    y = detail::interp(detail::kExpm1Table, u << (6 - FracBits), 0, 0);
  }
  return static_cast<q15_t>(rounding_rshift(y, 15 - FracBits));
}

constexpr q15_t relu_q(q15_t x) noexcept { return x > 0 ? x : q15_t{0}; }

/// The maths provider: table activations (the default everywhere). A provider has the same
/// static members; reference.hpp has FloatMaths (libm, then rounded) for tests.
struct TableMaths {
  static constexpr q15_t tanh(q15_t x_q3_12) noexcept { return tanh_q15(x_q3_12); }
  static constexpr q15_t sigmoid(q15_t x_q3_12) noexcept { return sigmoid_q15(x_q3_12); }
  template <int InFrac>  // input in Q(15-InFrac).InFrac, InFrac in [12, 15]
  static constexpr q15_t tanh_from(q15_t x) noexcept { return tanh_q15_from<InFrac>(x); }
  template <int InFrac>
  static constexpr q15_t sigmoid_from(q15_t x) noexcept { return sigmoid_q15_from<InFrac>(x); }
  template <int FracBits>
  static constexpr q15_t elu(q15_t x) noexcept { return elu_q<FracBits>(x); }
};

/// Activation kinds for generated code.
enum class Act : std::uint8_t { None, Relu, Elu, Tanh, Sigmoid };

/// In-place activation of n values in Q(15-F).F. Tanh and Sigmoid need F == 12 (Q3.12) and
/// leave the values in Q0.15.
#if QUADFX_ACTIVATIONS_MVE
/// MVE: 8 lanes of elu_q<F> for F in [6, 12], the same integers: |x| of the negative lanes as
/// unsigned 16-bit (|-32768| = 32768), the index clamped to the table's last point (whose guard
/// gives a zero difference), the interpolation in 16 bits (the expm1 table falls by at most
/// 512 per step and f < 2^(F-6) <= 64: |d f| < 2^15), both rounding shifts (of d f, and to
/// Q(15-F).F) by VRSHR (the add of half and the shift; the sums stay inside int16: d f <= 0 and
/// y <= 0, so it is the scalar add and shift), the positive lanes passed through by a max (the
/// table part is <= 0, and >= x where x <= 0: checked on every input, target.kernels).
template <int FracBits>
inline int16x8_t elu_q_mve(int16x8_t x) noexcept {
  static_assert(FracBits >= 6 && FracBits <= 12, "elu_q_mve: F in [6, 12]");
  constexpr int fb = FracBits - 6;
  const uint16x8_t u = vreinterpretq_u16_s16(vnegq_s16(x));
  uint16x8_t i = u;
  if constexpr (fb > 0) i = vshrq_n_u16(u, fb);
  i = vminq_u16(i, vdupq_n_u16(1024));
  const int16x8_t f = vreinterpretq_s16_u16(vandq_u16(u, vdupq_n_u16((1u << fb) - 1u)));
  const int16x8_t lo = vldrhq_gather_shifted_offset_s16(detail::kExpm1Table.v, i);
  const int16x8_t hi = vldrhq_gather_shifted_offset_s16(detail::kExpm1Table.v + 1, i);
  int16x8_t y = lo;
  if constexpr (fb > 0) y = vaddq_s16(lo, vrshrq_n_s16(vmulq_s16(vsubq_s16(hi, lo), f), fb));
  if constexpr (FracBits < 15) y = vrshrq_n_s16(y, 15 - FracBits);
  return vmaxq_s16(x, y);
}
#endif

template <Act A, int FracBits, typename Maths = TableMaths>
inline void activate(q15_t* x, int n) noexcept {
  static_assert(!(A == Act::Tanh || A == Act::Sigmoid) || FracBits == 12,
                "tanh/sigmoid take Q3.12 inputs (requantise the layer to F = 12)");
#if QUADFX_ACTIVATIONS_MVE
  if constexpr (A == Act::Elu && std::is_same_v<Maths, TableMaths> && FracBits >= 6 && FracBits <= 12) {
    const int full = n - n % 8;
    for (int i = 0; i < full; i += 8) vst1q_s16(x + i, elu_q_mve<FracBits>(vld1q_s16(x + i)));
    for (int i = full; i < n; ++i) x[i] = elu_q<FracBits>(x[i]);
    return;
  }
#endif
  for (int i = 0; i < n; ++i) {
    if constexpr (A == Act::Relu) x[i] = relu_q(x[i]);
    else if constexpr (A == Act::Elu) x[i] = Maths::template elu<FracBits>(x[i]);
    else if constexpr (A == Act::Tanh) x[i] = Maths::tanh(x[i]);
    else if constexpr (A == Act::Sigmoid) x[i] = Maths::sigmoid(x[i]);
  }
}

/// Fraction bits of the result of activate<A, FracBits>.
template <Act A, int FracBits>
inline constexpr int kActOutFrac = (A == Act::Tanh || A == Act::Sigmoid) ? 15 : FracBits;

}  // namespace quadfx::kern
