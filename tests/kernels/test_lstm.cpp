// LSTM kernel: state persists across calls, reset() clears it, streaming equals one run,
// and the fixed-point cell tracks the float reference (h, c and every gate).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "quadfx/kernels/lstm.hpp"
#include "quadfx/kernels/reference.hpp"
#include "quantize_helpers.hpp"

using namespace quadfx::kern;

namespace {

constexpr int kIn = 45, kH = 64;
using L16 = Lstm<kIn, kH, std::int16_t>;
using L8 = Lstm<kIn, kH, std::int8_t>;
using LF = LstmF<kIn, kH>;

// Float LSTM weights (PyTorch layout) and their quantisation as codegen would do it:
// x in Q3.12, h in Q0.15, gate pre-activations in Q3.12 (or the LSB sizes given).
template <typename WeightT>
struct QuantLstm {
  using L = Lstm<kIn, kH, WeightT>;
  std::vector<float> w_ih, w_hh, b_ih, b_hh;
  quadfx_test::QuantDense<kIn, 4 * kH, WeightT> ih;
  quadfx_test::QuantDense<kH, 4 * kH, WeightT> hh;
  explicit QuantLstm(std::uint32_t seed, double x_lsb = 1.0 / 4096, double gate_lsb = 1.0 / 4096) {
    std::mt19937 rng(seed);
    const float k = 1.0f / std::sqrt(static_cast<float>(kH));  // PyTorch's init range
    quadfx_test::fill_uniform(w_ih, 4 * kH * kIn, -k, k, rng);
    quadfx_test::fill_uniform(w_hh, 4 * kH * kH, -k, k, rng);
    quadfx_test::fill_uniform(b_ih, 4 * kH, -k, k, rng);
    quadfx_test::fill_uniform(b_hh, 4 * kH, -k, k, rng);
    ih.w = w_ih;
    ih.b.resize(4 * kH);
    for (int i = 0; i < 4 * kH; ++i) ih.b[i] = b_ih[i] + b_hh[i];  // folded offline
    ih.quantize(x_lsb, gate_lsb);
    hh.w = w_hh;
    hh.b.assign(4 * kH, 0.0f);
    hh.quantize(1.0 / 32768, gate_lsb);
  }
  typename L::Params params() const {
    return {{ih.packed.data(), ih.bq.data(), ih.rq.data()}, {hh.packed.data(), nullptr, hh.rq.data()}};
  }
  LF::Params fparams() const { return {w_ih.data(), w_hh.data(), b_ih.data(), b_hh.data()}; }
};

std::vector<std::vector<float>> make_sequence(int steps, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<std::vector<float>> xs(steps, std::vector<float>(kIn));
  for (auto& x : xs)
    for (auto& v : x) v = Q3_12::to_float(Q3_12::from_float(std::uniform_real_distribution<float>(-2.f, 2.f)(rng)));
  return xs;
}

void to_q(const std::vector<float>& x, q15_t* xq) {
  for (int i = 0; i < kIn; ++i) xq[i] = Q3_12::from_float(x[i]);
}

}  // namespace

TEST(Lstm, StatePersistsAcrossCallsAndResetClears) {
  QuantLstm<std::int16_t> q(1);
  const auto p = q.params();
  const auto xs = make_sequence(3, 2);
  alignas(8) q15_t x[kIn];
  to_q(xs[0], x);
  L16::State s;
  s.reset();
  L16::step(p, x, s);
  L16::State after_one = s;
  L16::step(p, x, s);  // same input, non-zero state: must differ from the first step
  EXPECT_NE(std::memcmp(after_one.h, s.h, sizeof s.h), 0) << "state did not carry over";
  EXPECT_NE(std::memcmp(after_one.c, s.c, sizeof s.c), 0);
  s.reset();
  for (int j = 0; j < kH; ++j) {
    ASSERT_EQ(s.h[j], 0);
    ASSERT_EQ(s.c[j], 0);
  }
  L16::step(p, x, s);  // after reset, the first step repeats exactly
  EXPECT_EQ(std::memcmp(after_one.h, s.h, sizeof s.h), 0);
  EXPECT_EQ(std::memcmp(after_one.c, s.c, sizeof s.c), 0);
}

TEST(Lstm, StreamingEqualsOneRunAndStateIsCallerOwned) {
  QuantLstm<std::int8_t> q(3);
  const auto p = q.params();
  const auto xs = make_sequence(12, 4);
  alignas(8) q15_t x[kIn];
  L8::State a, b, other;
  a.reset();
  b.reset();
  other.reset();
  for (int t = 0; t < 12; ++t) {
    to_q(xs[t], x);
    L8::step(p, x, a);
  }
  // b: 5 steps, interleaved with another stream using the same weights, then 7 more
  for (int t = 0; t < 5; ++t) {
    to_q(xs[t], x);
    L8::step(p, x, b);
    to_q(xs[11 - t], x);
    L8::step(p, x, other);
  }
  L8::State copy = b;  // state is a plain value: copy and continue
  for (int t = 5; t < 12; ++t) {
    to_q(xs[t], x);
    L8::step(p, x, copy);
  }
  EXPECT_EQ(std::memcmp(a.h, copy.h, sizeof a.h), 0);
  EXPECT_EQ(std::memcmp(a.c, copy.c, sizeof a.c), 0);
}

template <typename WeightT>
void fixed_vs_float(double tol_h, double tol_c, double tol_gate) {
  using L = Lstm<kIn, kH, WeightT>;
  QuantLstm<WeightT> q(7);
  const auto p = q.params();
  const auto fp = q.fparams();
  const auto xs = make_sequence(30, 8);
  typename L::State s;
  typename L::Gates g;
  LF::State sf;
  LF::Gates gf;
  s.reset();
  sf.reset();
  float eh = 0, ec = 0, eg = 0;
  alignas(8) q15_t x[kIn];
  for (int t = 0; t < 30; ++t) {
    to_q(xs[t], x);
    L::step(p, x, s, &g);
    LF::step(fp, xs[t].data(), sf, &gf);
    for (int j = 0; j < kH; ++j) {
      eh = std::max(eh, std::fabs(Q0_15::to_float(s.h[j]) - sf.h[j]));
      ec = std::max(ec, std::fabs(Q4_11::to_float(s.c[j]) - sf.c[j]));
      eg = std::max({eg, std::fabs(Q0_15::to_float(g.i[j]) - gf.i[j]), std::fabs(Q0_15::to_float(g.f[j]) - gf.f[j]),
                     std::fabs(Q0_15::to_float(g.g[j]) - gf.g[j]), std::fabs(Q0_15::to_float(g.o[j]) - gf.o[j])});
    }
  }
  std::printf("LSTM 45->64 int%d vs float over 30 steps: max |h| err %.5f, |c| err %.5f, gate err %.5f\n",
              static_cast<int>(8 * sizeof(WeightT)), eh, ec, eg);
  EXPECT_LT(eh, tol_h);
  EXPECT_LT(ec, tol_c);
  EXPECT_LT(eg, tol_gate);
}

TEST(Lstm, FixedVsFloatInt16) { fixed_vs_float<std::int16_t>(2e-3, 4e-3, 2e-3); }
TEST(Lstm, FixedVsFloatInt8) { fixed_vs_float<std::int8_t>(3e-2, 5e-2, 3e-2); }

TEST(Lstm, FloatMathsProviderIsolatesTableError) {
  // Swapping the maths policy changes only the activations; outputs stay close.
  QuantLstm<std::int16_t> q(9);
  const auto xs = make_sequence(10, 10);
  Lstm<kIn, kH, std::int16_t>::State a;
  Lstm<kIn, kH, std::int16_t, FloatMaths>::State b;
  a.reset();
  b.reset();
  const auto p = q.params();
  const Lstm<kIn, kH, std::int16_t, FloatMaths>::Params pf{p.input, p.recurrent};
  alignas(8) q15_t x[kIn];
  int max_diff = 0;
  for (int t = 0; t < 10; ++t) {
    to_q(xs[t], x);
    Lstm<kIn, kH, std::int16_t>::step(p, x, a);
    Lstm<kIn, kH, std::int16_t, FloatMaths>::step(pf, x, b);
    for (int j = 0; j < kH; ++j) max_diff = std::max(max_diff, std::abs(a.h[j] - b.h[j]));
  }
  EXPECT_LE(max_diff, 40);  // a few LSB per step, accumulated through the recurrence
}

namespace {

// h error of Lstm<kIn, kH, int16, TableMaths, G, C> against LstmF over 40 steps, inputs like a
// first layer's h (|x| <= 0.4 in Q0.15), weights as PyTorch initialises them: the regime of the
// later layers of a stack (gates within about +-1, c within about +-1).
template <int G, int C>
double small_regime_h_error(double* gate_max) {
  using L = Lstm<kIn, kH, std::int16_t, TableMaths, G, C>;
  static_assert(L::kGateFrac == G && L::kCellFrac == C, "formats are the type's");
  QuantLstm<std::int16_t> q(11, 1.0 / 32768, std::ldexp(1.0, -G));
  const typename L::Params p{q.params().input, q.params().recurrent};
  const auto fp = q.fparams();
  std::mt19937 rng(12);
  typename L::State s;
  LF::State sf;
  typename L::Gates g;
  LF::Gates gf;
  s.reset();
  sf.reset();
  double eh = 0.0;
  alignas(8) q15_t x[kIn];
  float xf[kIn];
  for (int t = 0; t < 40; ++t) {
    for (int i = 0; i < kIn; ++i) {
      x[i] = Q0_15::from_float(std::uniform_real_distribution<float>(-0.4f, 0.4f)(rng));
      xf[i] = Q0_15::to_float(x[i]);
    }
    L::step(p, x, s, &g);
    LF::step(fp, xf, sf, &gf);
    for (int j = 0; j < kH; ++j) {
      eh = std::max(eh, std::fabs(static_cast<double>(Q0_15::to_float(s.h[j])) - sf.h[j]));
      // the float gate pre-activations, through the inverse of sigmoid / tanh
      auto logit = [](double v) { return std::fabs(std::log(v / (1.0 - v))); };
      *gate_max = std::max({*gate_max, logit(gf.i[j]), logit(gf.f[j]), logit(gf.o[j]), std::fabs(std::atanh(static_cast<double>(gf.g[j])))});
    }
  }
  return eh;
}

}  // namespace

// Gates in Q1.14 and c in Q1.14 (what codegen gives a later layer of a stack whose calibrated
// gates and c stay within +-2 / headroom): the same kernel, the tables read on the finer
// inputs, tracks the float reference at least twice as closely as Q3.12 / Q4.11.
TEST(Lstm, NarrowGateAndCellFormatsTrackTheFloatReferenceCloser) {
  double gate_max = 0.0;
  const double e_default = small_regime_h_error<12, 11>(&gate_max);
  const double e_narrow = small_regime_h_error<14, 14>(&gate_max);
  std::printf("LSTM 45->64 int16, small gates (max |pre| %.2f): max |h| err Q3.12/Q4.11 %.2e, Q1.14/Q1.14 %.2e\n", gate_max,
              e_default, e_narrow);
  ASSERT_LT(gate_max, 2.0) << "the narrow formats must cover the gates for the comparison to hold";
  EXPECT_LT(e_narrow, 0.5 * e_default);
  EXPECT_LT(e_narrow, 1.5e-4);
}
