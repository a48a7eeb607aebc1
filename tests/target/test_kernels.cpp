// Kernel tests on the board: the same golden vectors as the host tests (bit-exact), and the
// DSP path (and on Armv8.1-M the MVE path) against the portable path on random and extreme
// data (bit-identical).
#include <cstdint>

#include "golden_check.hpp"
#include "harness.hpp"
#include "quadfx/kernels/dense.hpp"
#include "quadfx/kernels/lstm.hpp"
#include "quadfx/kernels/normalize.hpp"

using namespace quadfx_golden;

QFX_TEST(golden_requantize) { QFX_CHECK_EQ(check_requant(), 0); }
QFX_TEST(golden_activations) { QFX_CHECK_EQ(check_activations(), 0); }
QFX_TEST(golden_dense_int16) {
  QFX_CHECK_EQ(QUADFX_GOLDEN_DENSE(dense_i16_70x12, std::int16_t), 0);
  QFX_CHECK_EQ(QUADFX_GOLDEN_DENSE(dense_i16_37x5, std::int16_t), 0);
  QFX_CHECK_EQ(QUADFX_GOLDEN_DENSE(dense_i16_3x3, std::int16_t), 0);
  QFX_CHECK_EQ(QUADFX_GOLDEN_DENSE(dense_i16_256x16, std::int16_t), 0);
  QFX_CHECK_EQ(QUADFX_GOLDEN_DENSE(dense_i16_extreme_600x2, std::int16_t), 0);
}
QFX_TEST(golden_dense_int64_bias) {
  QFX_CHECK_EQ(QUADFX_GOLDEN_DENSE(dense_i16_bias40_37x5, std::int16_t), 0);
  QFX_CHECK_EQ(QUADFX_GOLDEN_DENSE(dense_i8_bias40_70x12, std::int8_t), 0);
  QFX_CHECK_EQ(QUADFX_GOLDEN_DENSE(dense_i16_bias62_9x6, std::int16_t), 0);
}
QFX_TEST(golden_dense_int8) {
  QFX_CHECK_EQ(QUADFX_GOLDEN_DENSE(dense_i8_70x12, std::int8_t), 0);
  QFX_CHECK_EQ(QUADFX_GOLDEN_DENSE(dense_i8_37x5, std::int8_t), 0);
  QFX_CHECK_EQ(QUADFX_GOLDEN_DENSE(dense_i8_3x3, std::int8_t), 0);
  QFX_CHECK_EQ(QUADFX_GOLDEN_DENSE(dense_i8_256x16, std::int8_t), 0);
  QFX_CHECK_EQ(QUADFX_GOLDEN_DENSE(dense_i8_600x6, std::int8_t), 0);
  QFX_CHECK_EQ(QUADFX_GOLDEN_DENSE(dense_i8_extreme_600x4, std::int8_t), 0);
}
QFX_TEST(golden_lstm_steps) {
  QFX_CHECK_EQ(QUADFX_GOLDEN_LSTM(lstm_i16_45x16, std::int16_t), 0);
  QFX_CHECK_EQ(QUADFX_GOLDEN_LSTM(lstm_i8_45x16, std::int8_t), 0);
  QFX_CHECK_EQ(QUADFX_GOLDEN_LSTM(lstm_i16_7x5, std::int16_t), 0);
}

namespace {
std::uint32_t g_rng = 2024u;
std::uint32_t rnd() noexcept {
  g_rng ^= g_rng << 13;
  g_rng ^= g_rng >> 17;
  g_rng ^= g_rng << 5;
  return g_rng;
}

// forward() (DSP on the board) against forward_portable() on `trials` random inputs; mode 0
// random, 1 all extremes (weights at the minimum, inputs -32768), 2 mixed extremes, 3 trained-
// network scale (accumulators within int32, so the MVE asm's vector requantisation runs; shifts
// from -2 on, so its scalar rows for a shift below 2 too), 4 full-range weights and inputs with
// small biases (accumulators of 30 - 36 bits: the MVE asm's vector requantisation of 64-bit
// accumulators, and its scalar rows where Y exceeds int32).
template <int In, int Out, typename W>
int dsp_vs_portable(int trials, int mode) noexcept {
  using D = quadfx::kern::Dense<In, Out, W>;
  alignas(8) static W packed[D::kPackedWeights];
  static std::int64_t bias[Out];
  static quadfx::kern::Requant rq[Out];
  alignas(8) static quadfx::kern::q15_t x[In];
  alignas(8) static quadfx::kern::q15_t y0[Out], y1[Out], y2[Out];
  const int wmin = sizeof(W) == 1 ? -128 : -32768;
  int bad = 0;
  for (int t = 0; t < trials; ++t) {
    for (std::size_t i = 0; i < D::kPackedWeights; ++i) {
      const int r = static_cast<int>(rnd());
      packed[i] = static_cast<W>(mode == 1 ? wmin : (mode == 2 ? ((r & 1) ? wmin : -wmin - 1) : (mode == 3 ? r >> 23 : r)));
    }
    for (int i = 0; i < In; ++i) {
      const int r = static_cast<int>(rnd());
      x[i] = static_cast<quadfx::kern::q15_t>(mode == 1 ? -32768 : (mode == 2 ? ((r & 2) ? -32768 : 32767) : (mode == 3 ? r >> 20 : r)));
    }
    for (int o = 0; o < Out; ++o) {
      bias[o] = static_cast<std::int64_t>(static_cast<std::int32_t>(rnd())) * (std::int64_t{1} << (rnd() % 31));  // up to 2^61
      rq[o] = {static_cast<std::int32_t>((1u << 30) | (rnd() >> 2)), static_cast<std::int32_t>(rnd() % 40) - 8};
      if (mode >= 3) {
        bias[o] = static_cast<std::int32_t>(rnd()) >> 9;
        rq[o].shift = static_cast<std::int32_t>(rnd() % 24) - 2;
      }
    }
    const typename D::Params p{packed, (t % 4 == 3) ? nullptr : bias, rq};  // every fourth trial without bias
    D::forward(p, x, y0);
    D::forward_portable(p, x, y1);
    for (int o = 0; o < Out; ++o) bad += y0[o] != y1[o];
#if QUADFX_KERNELS_MVE
    D::forward_dsp(p, x, y2);  // forward() is the MVE path here: the DSP path too
    for (int o = 0; o < Out; ++o) bad += y2[o] != y1[o];
#else
    (void)y2;
#endif
  }
  return bad;
}
}  // namespace

QFX_TEST(dsp_equals_portable_int16) {
  QFX_CHECK_EQ((dsp_vs_portable<256, 128, std::int16_t>(3, 0)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<70, 13, std::int16_t>(10, 0)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<5, 3, std::int16_t>(20, 0)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<1024, 4, std::int16_t>(2, 1)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<1024, 4, std::int16_t>(4, 2)), 0);
  // the MVE asm's shapes: In % 4 = 2, Out % 4 = 1 and 2 (the last rows by the DSP asm)
  QFX_CHECK_EQ((dsp_vs_portable<58, 13, std::int16_t>(10, 0)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<66, 6, std::int16_t>(10, 0)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<1026, 4, std::int16_t>(2, 1)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<1026, 4, std::int16_t>(4, 2)), 0);
  // trained-network scale (the vector requantisation of the MVE asm)
  QFX_CHECK_EQ((dsp_vs_portable<256, 128, std::int16_t>(4, 3)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<58, 13, std::int16_t>(12, 3)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<64, 6, std::int16_t>(12, 3)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<64, 256, std::int16_t>(4, 4)), 0);
  // The MVE int16 asm's other variants: 16 chunk pairs (x at constant offsets, the bases moved by
  // VADDs) without and with the tail pair, 32 pairs (x post-incremented, LE), on every mode.
  for (int mode = 0; mode <= 4; ++mode) {
    QFX_CHECK_EQ((dsp_vs_portable<128, 64, std::int16_t>(4, mode)), 0);
    QFX_CHECK_EQ((dsp_vs_portable<130, 8, std::int16_t>(4, mode)), 0);
    QFX_CHECK_EQ((dsp_vs_portable<256, 12, std::int16_t>(4, mode)), 0);
    QFX_CHECK_EQ((dsp_vs_portable<64, 12, std::int16_t>(4, mode)), 0);
  }
  QFX_CHECK_EQ((dsp_vs_portable<256, 128, std::int16_t>(4, 4)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<58, 13, std::int16_t>(12, 4)), 0);
}
QFX_TEST(dsp_equals_portable_int8) {
  QFX_CHECK_EQ((dsp_vs_portable<256, 128, std::int8_t>(3, 0)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<70, 13, std::int8_t>(10, 0)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<6, 3, std::int8_t>(20, 0)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<1027, 5, std::int8_t>(2, 1)), 0);  // 4 blocks of 64 chunks + tail
  QFX_CHECK_EQ((dsp_vs_portable<1027, 5, std::int8_t>(4, 2)), 0);
  // the MVE int8 asm's shapes (even chunk count, In % 4 = 0; Out % 4 = 1, 2: the last group by
  // the intrinsics), full range and trained-network scale
  QFX_CHECK_EQ((dsp_vs_portable<256, 128, std::int8_t>(4, 3)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<64, 13, std::int8_t>(12, 0)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<64, 13, std::int8_t>(12, 3)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<1024, 6, std::int8_t>(8, 4)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<1024, 6, std::int8_t>(4, 1)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<1024, 6, std::int8_t>(4, 2)), 0);
}

// normalize_quantize (the MVE float path on the M55) against its scalar loop, with and without
// the clip, on random values and on the edges: the rounding ties of InputQ, the rails, the clip
// bounds, subnormals, infinities and NaN.
QFX_TEST(normalize_quantize_equals_scalar) {
  using Q = quadfx::kern::Q<3, 12>;
  constexpr int kN = 58;  // 14 vectors and a tail of 2 (n = 55 .. 58 below: tails of 3, 0, 1, 2)
  static float raw[kN], mean[kN], inv_std[kN];
  static quadfx::kern::q15_t y0[kN], y1[kN];
  const float edges[] = {0.0f, -0.0f, 0.5f / 4096.0f, -0.5f / 4096.0f, 1.5f / 4096.0f, -1.5f / 4096.0f,
                         32767.0f / 4096.0f, 32767.5f / 4096.0f, 7.9998f, -2.5f / 4096.0f, -8.0f, -8.0002f, 5.0f, -5.0f, 5.0000005f, -5.0000005f,
                         1e-40f, -1e-40f, 1e30f, -1e30f, __builtin_inff(), -__builtin_inff(), __builtin_nanf("")};
  constexpr int kEdges = static_cast<int>(sizeof edges / sizeof edges[0]);
  constexpr float kClips[] = {5.0f, 0.0f};
  int bad = 0;
  for (int t = 0; t < 200; ++t) {
    for (int i = 0; i < kN; ++i) {
      const float u = static_cast<float>(static_cast<std::int32_t>(rnd())) * (1.0f / 2147483648.0f);  // [-1, 1)
      mean[i] = (i % 7 == 0) ? 0.0f : u * 0.5f;
      inv_std[i] = 0.1f + static_cast<float>(rnd() % 1000) * 0.1f;
      raw[i] = u * 12.0f;
      if (t % 2 == 1 && (rnd() % 2) == 0) {  // the normalised value is the edge itself
        mean[i] = 0.0f;
        inv_std[i] = 1.0f;
        raw[i] = edges[rnd() % kEdges];
      } else if (t % 4 == 2 && i % 3 == 0) {
        raw[i] = edges[rnd() % kEdges];
      }
    }
    for (const float clip : kClips) {
      for (int n = kN - 3; n <= kN; ++n) {
        for (int i = 0; i < kN; ++i) y0[i] = y1[i] = static_cast<quadfx::kern::q15_t>(0x5A5A);
        quadfx::kern::normalize_quantize<Q>(raw, mean, inv_std, clip, n, y0);
        quadfx::kern::normalize_quantize_scalar<Q>(raw, mean, inv_std, clip, 0, n, y1);
        for (int i = 0; i < kN; ++i) bad += y0[i] != y1[i];  // beyond n: both untouched
      }
    }
  }
  QFX_CHECK_EQ(bad, 0);
  quadfx::hal::log_printf("  normalize_quantize: %s\n", QUADFX_NORMALIZE_MVE ? "MVE float" : "scalar");
#if defined(__ARM_FEATURE_MVE) && (__ARM_FEATURE_MVE & 2)
  QFX_CHECK(QUADFX_NORMALIZE_MVE == 1);
#endif
}

namespace {
// forward_act<Elu, F> (the DSP path fuses the ELU into the requantisation) against forward() then
// activate<Elu, F>; requant factors spread so the outputs cover the int16 range, both rails
// included, and a layer without bias.
template <int In, int Out, int F>
int forward_act_vs_activate(int trials) noexcept {
  using D = quadfx::kern::Dense<In, Out, std::int16_t>;
  alignas(8) static std::int16_t packed[D::kPackedWeights];
  static std::int64_t bias[Out];
  static quadfx::kern::Requant rq[Out];
  alignas(8) static quadfx::kern::q15_t x[In];
  alignas(8) static quadfx::kern::q15_t y0[Out], y1[Out];
  int bad = 0;
  for (int t = 0; t < trials; ++t) {
    for (auto& w : packed) w = static_cast<std::int16_t>(rnd());
    for (auto& v : x) v = static_cast<quadfx::kern::q15_t>(rnd());
    for (int o = 0; o < Out; ++o) {
      bias[o] = static_cast<std::int64_t>(static_cast<std::int32_t>(rnd())) << (rnd() % 24);
      rq[o] = quadfx::kern::make_requant(1.0 / static_cast<double>(std::int64_t{1} << (14 + rnd() % 24)));
    }
    const typename D::Params p{packed, (t % 3 == 2) ? nullptr : bias, rq};
    D::template forward_act<quadfx::kern::Act::Elu, F>(p, x, y0);
    D::forward(p, x, y1);
    quadfx::kern::activate<quadfx::kern::Act::Elu, F>(y1, Out);
    for (int o = 0; o < Out; ++o) bad += y0[o] != y1[o];
  }
  return bad;
}
}  // namespace

QFX_TEST(forward_act_elu_equals_forward_then_activate) {
  QFX_CHECK_EQ((forward_act_vs_activate<58, 256, 11>(4)), 0);
  QFX_CHECK_EQ((forward_act_vs_activate<256, 16, 10>(6)), 0);
  QFX_CHECK_EQ((forward_act_vs_activate<37, 5, 6>(30)), 0);
  QFX_CHECK_EQ((forward_act_vs_activate<7, 3, 8>(30)), 0);
  QFX_CHECK_EQ((forward_act_vs_activate<64, 12, 12>(30)), 0);
  QFX_CHECK_EQ((forward_act_vs_activate<70, 13, 15>(30)), 0);
  QFX_CHECK_EQ((forward_act_vs_activate<9, 4, 4>(30)), 0);  // F < 6: not fused, the same call
}

// An input that is only 2-byte aligned must not fault (ldrd/ldmia need word alignment) and
// must give the same integers.
QFX_TEST(dense_unaligned_input) {
  using D = quadfx::kern::Dense<70, 12, std::int16_t>;
  alignas(8) static std::int16_t packed[D::kPackedWeights];
  D::pack_weights(dense_i16_70x12::w, packed);
  alignas(8) static quadfx::kern::q15_t buf[71];
  quadfx::kern::q15_t* unaligned = buf + 1;
  for (int i = 0; i < 70; ++i) unaligned[i] = dense_i16_70x12::x[i];
  quadfx::kern::q15_t y[12];
  D::forward({packed, dense_i16_70x12::bias, dense_i16_70x12::requant}, unaligned, y);
  int bad = 0;
  for (int o = 0; o < 12; ++o) bad += y[o] != dense_i16_70x12::y[o];
  QFX_CHECK_EQ(bad, 0);
}

#if QUADFX_ACTIVATIONS_DSP
// The pair-table tanh / sigmoid (the LSTM cell's, DSP path) against the scalar tables on every
// int16 input, for each input format.
template <int F>
int dsp_table_mismatches() noexcept {
  int bad = 0;
  for (int x = -32768; x < 32768; ++x) {
    const auto q = static_cast<quadfx::kern::q15_t>(x);
    bad += quadfx::kern::table_q15_dsp<false, F>(q) != quadfx::kern::tanh_q15_from<F>(q);
    bad += quadfx::kern::table_q15_dsp<true, F>(q) != quadfx::kern::sigmoid_q15_from<F>(q);
  }
  return bad;
}
QFX_TEST(dsp_pair_tables_equal_scalar_on_every_input) {
  QFX_CHECK_EQ(dsp_table_mismatches<12>(), 0);
  QFX_CHECK_EQ(dsp_table_mismatches<13>(), 0);
  QFX_CHECK_EQ(dsp_table_mismatches<14>(), 0);
  QFX_CHECK_EQ(dsp_table_mismatches<15>(), 0);
}
#endif

#if QUADFX_ACTIVATIONS_MVE
// The vector tables against the scalar ones on every int16 input.
QFX_TEST(mve_tables_equal_scalar_on_every_input) {
  int bad = 0;
  alignas(8) static quadfx::kern::q15_t x[8], yt[8], ys[8];
  for (int base = -32768; base < 32768; base += 8) {
    for (int k = 0; k < 8; ++k) x[k] = static_cast<quadfx::kern::q15_t>(base + k);
    vst1q_s16(yt, quadfx::kern::table_q15_mve<false>(vld1q_s16(x)));
    vst1q_s16(ys, quadfx::kern::table_q15_mve<true>(vld1q_s16(x)));
    for (int k = 0; k < 8; ++k) {
      bad += yt[k] != quadfx::kern::tanh_q15(x[k]);
      bad += ys[k] != quadfx::kern::sigmoid_q15(x[k]);
    }
  }
  QFX_CHECK_EQ(bad, 0);
}

// The vector ELU against the scalar one on every int16 input, for the formats it covers.
template <int F>
int elu_mve_mismatches() noexcept {
  int bad = 0;
  alignas(8) static quadfx::kern::q15_t x[8], y[8];
  for (int base = -32768; base < 32768; base += 8) {
    for (int k = 0; k < 8; ++k) x[k] = static_cast<quadfx::kern::q15_t>(base + k);
    vst1q_s16(y, quadfx::kern::elu_q_mve<F>(vld1q_s16(x)));
    for (int k = 0; k < 8; ++k) bad += y[k] != quadfx::kern::elu_q<F>(x[k]);
  }
  return bad;
}
QFX_TEST(mve_elu_equals_scalar_on_every_input) {
  QFX_CHECK_EQ(elu_mve_mismatches<6>(), 0);
  QFX_CHECK_EQ(elu_mve_mismatches<7>(), 0);
  QFX_CHECK_EQ(elu_mve_mismatches<8>(), 0);
  QFX_CHECK_EQ(elu_mve_mismatches<9>(), 0);
  QFX_CHECK_EQ(elu_mve_mismatches<10>(), 0);
  QFX_CHECK_EQ(elu_mve_mismatches<11>(), 0);
  QFX_CHECK_EQ(elu_mve_mismatches<12>(), 0);
}

// The vector LSTM cell against the scalar one (a step that reports its gates) from the same
// state, on random and saturating gate projections and cell states.
QFX_TEST(mve_lstm_cell_equals_scalar) {
  using L = quadfx::kern::Lstm<12, 16, std::int16_t>;
  alignas(8) static std::int16_t wih[L::InputDense::kPackedWeights], whh[L::RecurrentDense::kPackedWeights];
  static std::int64_t bias[L::kGates];
  static quadfx::kern::Requant rq[L::kGates];
  alignas(8) static quadfx::kern::q15_t x[12];
  static L::State s0, s1;
  static L::Gates g;
  int bad = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const bool extreme = trial % 4 == 3;
    for (auto& w : wih) w = static_cast<std::int16_t>(rnd());
    for (auto& w : whh) w = static_cast<std::int16_t>(rnd());
    for (int k = 0; k < L::kGates; ++k) {
      bias[k] = static_cast<std::int32_t>(rnd()) >> (extreme ? 0 : 6);
      rq[k] = quadfx::kern::make_requant(extreme ? 1.0 / 1024.0 : 1.0 / (1 << 20));
    }
    for (auto& v : x) v = static_cast<quadfx::kern::q15_t>(rnd());
    for (int j = 0; j < 16; ++j) {
      s0.h[j] = static_cast<quadfx::kern::q15_t>(rnd());
      s0.c[j] = static_cast<quadfx::kern::q15_t>(extreme ? ((rnd() & 1) ? 32767 : -32768) : rnd());
    }
    s1 = s0;
    const L::Params p{{wih, bias, rq}, {whh, nullptr, rq}};
    L::step(p, x, s0, &g);
    L::step(p, x, s1, nullptr);
    for (int j = 0; j < 16; ++j) {
      if (bad == 0 && ((s0.h[j] != s1.h[j]) || (s0.c[j] != s1.c[j])))
        quadfx::hal::log_printf("  first mismatch: trial %d unit %d: h %d / %d, c %d / %d (scalar / vector)\n", trial, j,
                                s0.h[j], s1.h[j], s0.c[j], s1.c[j]);
      bad += (s0.h[j] != s1.h[j]) + (s0.c[j] != s1.c[j]);
    }
  }
  QFX_CHECK_EQ(bad, 0);
}
#endif

QFX_TEST(kernels_path_reported) {
  quadfx::hal::log_printf("  kernels path: %s\n", QUADFX_KERNELS_MVE ? "MVE (VMLALDAV, gathers) + DSP requantisation"
                                                 : (QUADFX_KERNELS_DSP ? "DSP (SMLALD/SMLAD inline asm)" : "portable"));
#if defined(__ARM_FEATURE_DSP) && __ARM_FEATURE_DSP
  QFX_CHECK(QUADFX_KERNELS_DSP == 1);  // the M4/M7/M33/M55 builds must exercise the DSP path
#endif
#if defined(__ARM_FEATURE_MVE) && (__ARM_FEATURE_MVE & 1)
  QFX_CHECK(QUADFX_KERNELS_MVE == 1);  // and the M55 build the MVE path
#endif
}

int main() { return qfx_test::run_all("kernels"); }
