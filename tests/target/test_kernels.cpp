// Kernel tests on the board: the same golden vectors as the host tests (bit-exact), and the
// DSP path against the portable path on random and extreme data (bit-identical).
#include <cstdint>

#include "golden_check.hpp"
#include "harness.hpp"
#include "quadfx/kernels/dense.hpp"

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
// random, 1 all extremes (weights at the minimum, inputs -32768), 2 mixed extremes.
template <int In, int Out, typename W>
int dsp_vs_portable(int trials, int mode) noexcept {
  using D = quadfx::kern::Dense<In, Out, W>;
  alignas(8) static W packed[D::kPackedWeights];
  static std::int64_t bias[Out];
  static quadfx::kern::Requant rq[Out];
  alignas(8) static quadfx::kern::q15_t x[In];
  alignas(8) static quadfx::kern::q15_t y0[Out], y1[Out];
  const int wmin = sizeof(W) == 1 ? -128 : -32768;
  int bad = 0;
  for (int t = 0; t < trials; ++t) {
    for (std::size_t i = 0; i < D::kPackedWeights; ++i) {
      const int r = static_cast<int>(rnd());
      packed[i] = static_cast<W>(mode == 1 ? wmin : (mode == 2 ? ((r & 1) ? wmin : -wmin - 1) : r));
    }
    for (int i = 0; i < In; ++i) {
      const int r = static_cast<int>(rnd());
      x[i] = static_cast<quadfx::kern::q15_t>(mode == 1 ? -32768 : (mode == 2 ? ((r & 2) ? -32768 : 32767) : r));
    }
    for (int o = 0; o < Out; ++o) {
      bias[o] = static_cast<std::int64_t>(static_cast<std::int32_t>(rnd())) * (std::int64_t{1} << (rnd() % 31));  // up to 2^61
      rq[o] = {static_cast<std::int32_t>((1u << 30) | (rnd() >> 2)), static_cast<std::int32_t>(rnd() % 40) - 8};
    }
    const typename D::Params p{packed, bias, rq};
    D::forward(p, x, y0);
    D::forward_portable(p, x, y1);
    for (int o = 0; o < Out; ++o) bad += y0[o] != y1[o];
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
}
QFX_TEST(dsp_equals_portable_int8) {
  QFX_CHECK_EQ((dsp_vs_portable<256, 128, std::int8_t>(3, 0)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<70, 13, std::int8_t>(10, 0)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<6, 3, std::int8_t>(20, 0)), 0);
  QFX_CHECK_EQ((dsp_vs_portable<1027, 5, std::int8_t>(2, 1)), 0);  // 4 blocks of 64 chunks + tail
  QFX_CHECK_EQ((dsp_vs_portable<1027, 5, std::int8_t>(4, 2)), 0);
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

QFX_TEST(kernels_path_reported) {
  quadfx::hal::log_printf("  kernels path: %s\n", QUADFX_KERNELS_DSP ? "DSP (SMLALD/SMLAD inline asm)" : "portable");
#if defined(__ARM_FEATURE_DSP) && __ARM_FEATURE_DSP
  QFX_CHECK(QUADFX_KERNELS_DSP == 1);  // the M4/M7 builds must exercise the DSP path
#endif
}

int main() { return qfx_test::run_all("kernels"); }
