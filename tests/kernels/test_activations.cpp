// Table activations against libm, exhaustively over all 65536 int16 inputs: the error bounds
// stated in activations.hpp. Also symmetry, monotonicity, and the maths-provider swap.
#include <gtest/gtest.h>

#include <cmath>

#include "quadfx/kernels/activations.hpp"
#include "quadfx/kernels/reference.hpp"

using namespace quadfx::kern;

namespace {
double max_err_lsb(double (*exact)(double), q15_t (*f)(q15_t), double in_lsb, double out_lsb) {
  double worst = 0;
  for (int x = -32768; x <= 32767; ++x) {
    const double want = exact(x * in_lsb);
    const double got = f(static_cast<q15_t>(x)) * out_lsb;
    worst = std::max(worst, std::fabs(got - want) / out_lsb);
  }
  return worst;
}
double tanh_d(double x) { return std::tanh(x); }
double sigmoid_d(double x) { return 1.0 / (1.0 + std::exp(-x)); }
double elu_d(double x) { return x > 0 ? x : std::expm1(x); }
q15_t tanh_fn(q15_t x) { return tanh_q15(x); }
q15_t sigmoid_fn(q15_t x) { return sigmoid_q15(x); }
template <int F>
q15_t elu_fn(q15_t x) { return elu_q<F>(x); }
template <int F>
q15_t tanh_from_fn(q15_t x) { return tanh_q15_from<F>(x); }
template <int F>
q15_t sigmoid_from_fn(q15_t x) { return sigmoid_q15_from<F>(x); }
template <int F>
q15_t tanh_via_q3_12(q15_t x) { return tanh_q15(convert_q<F, 12>(x)); }  // rounding the input first
template <int F>
double elu_err() { return max_err_lsb(elu_d, elu_fn<F>, std::ldexp(1.0, -F), std::ldexp(1.0, -F)); }
}  // namespace

TEST(Activations, TanhWithinTwoLsb) {
  const double e = max_err_lsb(tanh_d, tanh_fn, 1.0 / 4096, 1.0 / 32768);
  RecordProperty("tanh_max_err_lsb", std::to_string(e));
  std::printf("tanh_q15 max error %.3f LSB of Q0.15\n", e);
  EXPECT_LE(e, 2.0);
}

TEST(Activations, SigmoidWithinOneLsb) {
  const double e = max_err_lsb(sigmoid_d, sigmoid_fn, 1.0 / 4096, 1.0 / 32768);
  std::printf("sigmoid_q15 max error %.3f LSB of Q0.15\n", e);
  EXPECT_LE(e, 1.0);
}

// Inputs in Q2.13 .. Q0.15 (LSTM gates and cell states of narrow formats): the same tables,
// interpolated on the input's own fraction bits, keep the Q3.12 bounds against the exact
// function of the exact input; rounding the input to Q3.12 first would not.
TEST(Activations, FinerInputFormatsKeepTheBounds) {
  const double t13 = max_err_lsb(tanh_d, tanh_from_fn<13>, 1.0 / 8192, 1.0 / 32768);
  const double t14 = max_err_lsb(tanh_d, tanh_from_fn<14>, 1.0 / 16384, 1.0 / 32768);
  const double t15 = max_err_lsb(tanh_d, tanh_from_fn<15>, 1.0 / 32768, 1.0 / 32768);
  const double s13 = max_err_lsb(sigmoid_d, sigmoid_from_fn<13>, 1.0 / 8192, 1.0 / 32768);
  const double s14 = max_err_lsb(sigmoid_d, sigmoid_from_fn<14>, 1.0 / 16384, 1.0 / 32768);
  const double s15 = max_err_lsb(sigmoid_d, sigmoid_from_fn<15>, 1.0 / 32768, 1.0 / 32768);
  const double rounded = max_err_lsb(tanh_d, tanh_via_q3_12<15>, 1.0 / 32768, 1.0 / 32768);
  std::printf("tanh_q15_from<13/14/15> %.3f %.3f %.3f, sigmoid_q15_from %.3f %.3f %.3f LSB of Q0.15; "
              "tanh of Q0.15 rounded to Q3.12 %.3f\n", t13, t14, t15, s13, s14, s15, rounded);
  for (double e : {t13, t14, t15}) EXPECT_LE(e, 2.0);
  for (double e : {s13, s14, s15}) EXPECT_LE(e, 1.0);
  EXPECT_GT(rounded, 3.0);
}

TEST(Activations, EluWithinStatedBound) {
  const double e12 = elu_err<12>(), e10 = elu_err<10>(), e8 = elu_err<8>(), e4 = elu_err<4>();
  const double e13 = elu_err<13>(), e15 = elu_err<15>();
  std::printf("elu max error (LSB of the format): F=4 %.3f F=8 %.3f F=10 %.3f F=12 %.3f F=13 %.3f F=15 %.3f\n",
              e4, e8, e10, e12, e13, e15);
  EXPECT_LE(e4, 1.0);
  EXPECT_LE(e8, 1.0);
  EXPECT_LE(e10, 1.0);
  EXPECT_LE(e12, 1.0);
  EXPECT_LE(e13, 3.0);
  EXPECT_LE(e15, 3.0);
}

TEST(Activations, SymmetryAndMonotonicity) {
  for (int x = -32767; x <= 32767; ++x) {
    const auto q = static_cast<q15_t>(x);
    ASSERT_EQ(tanh_q15(q), -tanh_q15(static_cast<q15_t>(-x))) << x;
    ASSERT_EQ(sigmoid_q15(q) + sigmoid_q15(static_cast<q15_t>(-x)), 32768) << x;
    if (x > -32767) {
      ASSERT_LE(tanh_q15(static_cast<q15_t>(x - 1)), tanh_q15(q));
      ASSERT_LE(sigmoid_q15(static_cast<q15_t>(x - 1)), sigmoid_q15(q));
      ASSERT_LE(elu_q<12>(static_cast<q15_t>(x - 1)), elu_q<12>(q));
    }
  }
  EXPECT_EQ(tanh_q15(0), 0);
  EXPECT_EQ(sigmoid_q15(0), 16384);
  EXPECT_EQ(tanh_q15(-32768), -32767);
  EXPECT_EQ(elu_q<12>(5000), 5000);
  EXPECT_EQ(relu_q(-5), 0);
  EXPECT_EQ(relu_q(5), 5);
}

TEST(Activations, FloatMathsProviderSwapsIn) {
  // The policy the LSTM uses: FloatMaths rounds libm, so it is within 0.5 LSB and differs
  // from the tables somewhere (it is a different implementation).
  int differ = 0;
  for (int x = -32768; x <= 32767; x += 7) {
    const auto q = static_cast<q15_t>(x);
    const double want = std::min(32767.0, std::tanh(x / 4096.0) * 32768.0);  // Q0.15 tops at 32767
    EXPECT_LE(std::fabs(FloatMaths::tanh(q) - want), 0.5 + 1e-9);
    differ += FloatMaths::tanh(q) != TableMaths::tanh(q);
  }
  EXPECT_GT(differ, 0);
  q15_t v[3] = {-4096, 0, 4096};
  activate<Act::Tanh, 12, FloatMaths>(v, 3);
  EXPECT_EQ(v[0], -24956);
  EXPECT_EQ(v[2], 24956);
}
