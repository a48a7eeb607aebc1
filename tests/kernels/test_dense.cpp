// Dense: packing round trip, bias/requant semantics, fixed-point vs float error bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "quadfx/kernels/dense.hpp"
#include "quadfx/kernels/reference.hpp"
#include "quantize_helpers.hpp"

using namespace quadfx::kern;
using quadfx_test::QuantDense;

TEST(Dense, PackedLayoutSizes) {
  using D16 = Dense<70, 12, std::int16_t>;
  static_assert(D16::kRows == 2 && D16::kChunks == 17 && D16::kTail == 2);
  static_assert(D16::kPackedWeights == 6 * (17 * 2 * 4 + 4));
  using D8 = Dense<70, 12, std::int8_t>;
  static_assert(D8::kRows == 4 && D8::kPackedWeights == 3 * (17 * 4 * 4 + 8));
  using D8b = Dense<37, 5, std::int8_t>;  // 2 groups, tail 1 -> 4 bytes per group
  static_assert(D8b::kGroups == 2 && D8b::kTailPadded == 4);
  // pack_weights is constexpr: codegen can run it at compile time too
  constexpr auto packed = [] {
    struct { std::int8_t v[Dense<4, 1, std::int8_t>::kPackedWeights]; } p{};
    const std::int8_t w[4] = {1, 2, 3, 4};
    Dense<4, 1, std::int8_t>::pack_weights(w, p.v);
    return p;
  }();
  EXPECT_EQ(packed.v[0], 1);
  EXPECT_EQ(packed.v[1], 3);  // int8 word order W0, W2, W1, W3
  EXPECT_EQ(packed.v[2], 2);
  EXPECT_EQ(packed.v[3], 4);
  EXPECT_EQ(packed.v[4], 0);  // zero-padded rows 1..3
}

TEST(Dense, BiasAndRequantSemantics) {
  // 1 x 5 layer, weights 1..5, x = 100 each: acc = 1500 + bias
  using D = Dense<5, 1, std::int16_t>;
  const std::int16_t w[5] = {1, 2, 3, 4, 5};
  alignas(8) std::int16_t packed[D::kPackedWeights];
  D::pack_weights(w, packed);
  const std::int64_t bias[1] = {548};
  const Requant rq[1] = {make_requant(1.0 / 16.0)};
  alignas(8) const q15_t x[5] = {100, 100, 100, 100, 100};
  q15_t y[1];
  D::forward({packed, bias, rq}, x, y);
  EXPECT_EQ(y[0], 128);  // (1500 + 548) / 16 = 128
  D::forward({packed, nullptr, rq}, x, y);
  EXPECT_EQ(y[0], 94);  // 1500 / 16 = 93.75 -> 94
}

template <typename WeightT, int In, int Out>
void fixed_vs_float(std::uint32_t seed, double* err_quant_lsb, double* err_float_lsb, double* bound_lsb) {
  std::mt19937 rng(seed);
  QuantDense<In, Out, WeightT> q;
  quadfx_test::fill_uniform(q.w, static_cast<std::size_t>(In) * Out, -0.5f / std::sqrt(float(In)) * 3, 0.5f / std::sqrt(float(In)) * 3, rng);
  quadfx_test::fill_uniform(q.b, Out, -0.2f, 0.2f, rng);
  const double sx = 1.0 / 4096, so = 1.0 / 2048;  // in Q3.12, out Q4.11
  q.quantize(sx, so);
  const auto wd = q.w_dequant();
  const auto bd = q.b_dequant();
  *err_quant_lsb = *err_float_lsb = *bound_lsb = 0;
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<float> xf(In);
    alignas(8) q15_t xq[In];
    for (int i = 0; i < In; ++i) {
      xq[i] = Q3_12::from_float(std::uniform_real_distribution<float>(-2.0f, 2.0f)(rng));
      xf[i] = Q3_12::to_float(xq[i]);
    }
    alignas(8) q15_t y[Out];
    Dense<In, Out, WeightT>::forward(q.params(), xq, y);
    float yq[Out], yf[Out];
    DenseF<In, Out>::forward({wd.data(), bd.data()}, xf.data(), yq);     // same integers, in float
    DenseF<In, Out>::forward({q.w.data(), q.b.data()}, xf.data(), yf);  // the float layer
    for (int o = 0; o < Out; ++o) {
      // bound on |fixed - float layer|: weight rounding + bias rounding + output rounding
      double b = 0.5 * q.in_scale * q.w_scale[o];
      for (int i = 0; i < In; ++i) b += std::fabs(xf[i]) * 0.5 * q.w_scale[o];
      const double bl = b / so + 0.5 + 1e-6;
      const double got = y[o] * so;
      if (std::fabs(yq[o]) < 15.9) *err_quant_lsb = std::max(*err_quant_lsb, std::fabs(got - yq[o]) / so);
      if (std::fabs(yf[o]) < 15.9) {
        const double ef = std::fabs(got - yf[o]) / so;
        *err_float_lsb = std::max(*err_float_lsb, ef);
        EXPECT_LE(ef, bl) << "output " << o;
      }
      *bound_lsb = std::max(*bound_lsb, bl);
    }
  }
}

TEST(Dense, FixedVsFloatInt16) {
  double eq, ef, bound;
  fixed_vs_float<std::int16_t, 256, 128>(1, &eq, &ef, &bound);
  std::printf("int16 256x128: vs dequantised float %.3f LSB, vs float layer %.3f LSB (bound %.2f), LSB = 2^-11\n", eq, ef, bound);
  EXPECT_LE(eq, 0.5 + 1e-3);  // only the final rounding remains
  EXPECT_LE(ef, 1.0);
}

TEST(Dense, FixedVsFloatInt8) {
  double eq, ef, bound;
  fixed_vs_float<std::int8_t, 256, 128>(2, &eq, &ef, &bound);
  std::printf("int8 256x128: vs dequantised float %.3f LSB, vs float layer %.3f LSB (bound %.2f), LSB = 2^-11\n", eq, ef, bound);
  EXPECT_LE(eq, 0.5 + 1e-3);
  fixed_vs_float<std::int8_t, 70, 12>(3, &eq, &ef, &bound);
  EXPECT_LE(eq, 0.5 + 1e-3);
}

TEST(Dense, ActivationChainMatchesFloat) {
  // 70 -> 64 ELU -> 12: integer chain vs float chain on the same (dequantised) weights.
  std::mt19937 rng(5);
  QuantDense<70, 64, std::int16_t> l1;
  QuantDense<64, 12, std::int16_t> l2;
  quadfx_test::fill_uniform(l1.w, 70 * 64, -0.3f, 0.3f, rng);
  quadfx_test::fill_uniform(l1.b, 64, -0.1f, 0.1f, rng);
  quadfx_test::fill_uniform(l2.w, 64 * 12, -0.3f, 0.3f, rng);
  quadfx_test::fill_uniform(l2.b, 12, -0.1f, 0.1f, rng);
  l1.quantize(1.0 / 4096, 1.0 / 2048);  // hidden in Q4.11
  l2.quantize(1.0 / 2048, 1.0 / 2048);
  double worst = 0;
  for (int t = 0; t < 50; ++t) {
    alignas(8) q15_t x[70];
    float xf[70];
    for (int i = 0; i < 70; ++i) {
      x[i] = Q3_12::from_float(std::uniform_real_distribution<float>(-1.5f, 1.5f)(rng));
      xf[i] = Q3_12::to_float(x[i]);
    }
    alignas(8) q15_t h[64];
    alignas(8) q15_t y[12];
    Dense<70, 64, std::int16_t>::forward(l1.params(), x, h);
    activate<Act::Elu, 11>(h, 64);
    alignas(8) q15_t h_act[64];  // the layer with its activation, as generated code calls it
    Dense<70, 64, std::int16_t>::forward_act<Act::Elu, 11>(l1.params(), x, h_act);
    for (int o = 0; o < 64; ++o) ASSERT_EQ(h_act[o], h[o]) << "forward_act row " << o;
    Dense<64, 12, std::int16_t>::forward(l2.params(), h, y);
    float hf[64], yf[12];
    DenseF<70, 64>::forward({l1.w.data(), l1.b.data()}, xf, hf);
    activate_f<Act::Elu>(hf, 64);
    DenseF<64, 12>::forward({l2.w.data(), l2.b.data()}, hf, yf);
    for (int o = 0; o < 12; ++o) worst = std::max(worst, std::fabs(y[o] / 2048.0 - yf[o]));
  }
  std::printf("70-64(ELU)-12 int16 chain: max |fixed - float| = %.5f (%.2f LSB of Q4.11)\n", worst, worst * 2048);
  EXPECT_LT(worst * 2048, 8.0);
}
