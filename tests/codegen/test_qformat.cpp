// Codegen's Q formats (fraction bits from the calibrated range, per-channel weights, the
// requantisation constants) and its weight packing against the kernels' own.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "quadfx/codegen/emit.hpp"
#include "quadfx/codegen/example.hpp"
#include "quadfx/codegen/quantize.hpp"
#include "quadfx/kernels/activations.hpp"
#include "quadfx/kernels/dense.hpp"
#include "quadfx/kernels/gru.hpp"
#include "quadfx/kernels/lstm.hpp"
#include "quadfx/kernels/reference.hpp"

namespace qc = quadfx::codegen;
namespace kern = quadfx::kern;

TEST(QFormat, FracBitsCoverTheRangeWithTheMostPrecision) {
  for (double a : {1e-6, 0.01, 0.3, 0.49, 0.5, 0.99, 1.0, 1.01, 3.9, 4.0, 7.99, 100.0, 30000.0}) {
    for (double headroom : {1.0, 1.25, 2.0}) {
      const int f = qc::choose_frac_bits(a, headroom);
      ASSERT_GE(f, 0);
      ASSERT_LE(f, 15);
      const double limit = std::ldexp(1.0, 15 - f);  // format covers (-limit, limit)
      if (a * headroom >= 32768.0) continue;  // beyond int16: clamped to Q15.0
      EXPECT_GT(limit, a * headroom) << "a=" << a << " headroom=" << headroom;
      if (f < 15) {
        EXPECT_LE(limit / 2.0, a * headroom) << "one more fraction bit would also cover a=" << a;
      }
    }
  }
  EXPECT_EQ(qc::choose_frac_bits(0.0, 1.25), 15);
  EXPECT_EQ(qc::choose_frac_bits(1e9, 1.0), 0) << "clamped to Q15.0";
}

TEST(QFormat, PerChannelWeightsUseTheFullRangeAndRoundToNearest) {
  qc::SeededRng rng(7);
  for (int bits : {8, 16}) {
    std::vector<double> w(6 * 9);
    for (auto& v : w) v = rng.uniform(-2.0, 2.0);
    for (int c = 0; c < 9; ++c) w[2 * 9 + c] *= 1e-3;  // a row with tiny weights keeps its precision
    for (int c = 0; c < 9; ++c) w[4 * 9 + c] = 0.0;    // an all-zero row
    const auto m = qc::quantize_matrix(w, 6, 9, bits);
    const int qmax = (1 << (bits - 1)) - 1;
    for (int r = 0; r < 6; ++r) {
      int peak = 0;
      for (int c = 0; c < 9; ++c) {
        const int q = m.q[static_cast<std::size_t>(r) * 9 + c];
        peak = std::max(peak, std::abs(q));
        EXPECT_LE(std::fabs(q * m.scale[r] - w[static_cast<std::size_t>(r) * 9 + c]), m.scale[r] * 0.5 + 1e-15);
      }
      EXPECT_EQ(peak, r == 4 ? 0 : qmax) << "row " << r;
    }
  }
}

TEST(QFormat, RequantConstantsStandForTheRealFactor) {
  for (double f : {1e-7, 3.1e-4, 0.0123, 0.5, 0.999, 1.0, 3.75, 1000.0}) {
    const auto r = kern::make_requant(f);
    EXPECT_NEAR(kern::requant_scale(r) / f, 1.0, 1e-9) << f;
  }
}

namespace {

template <int In, int Out, typename W>
void expect_same_packing(std::uint64_t seed) {
  using D = kern::Dense<In, Out, W>;
  qc::SeededRng rng(seed);
  const int qmax = sizeof(W) == 1 ? 127 : 32767;
  std::vector<std::int32_t> rm(static_cast<std::size_t>(In) * Out);
  for (auto& v : rm) v = static_cast<std::int32_t>(std::floor(rng.uniform(-qmax, qmax)));
  std::vector<W> rmw(rm.begin(), rm.end()), kp(D::kPackedWeights);
  D::pack_weights(rmw.data(), kp.data());
  const auto ours = qc::pack_dense_weights(rm, Out, In, sizeof(W) == 1 ? 8 : 16);
  ASSERT_EQ(ours.size(), D::kPackedWeights) << In << "x" << Out;
  for (std::size_t i = 0; i < ours.size(); ++i) ASSERT_EQ(ours[i], kp[i]) << In << "x" << Out << " at " << i;
}

}  // namespace

TEST(Packing, CodegenPacksExactlyAsTheKernels) {
  expect_same_packing<5, 3, std::int8_t>(1);
  expect_same_packing<5, 3, std::int16_t>(2);
  expect_same_packing<7, 6, std::int8_t>(3);
  expect_same_packing<7, 6, std::int16_t>(4);
  expect_same_packing<3, 9, std::int8_t>(5);
  expect_same_packing<58, 256, std::int8_t>(6);
  expect_same_packing<64, 1, std::int16_t>(7);
  expect_same_packing<49, 256, std::int16_t>(8);
}
