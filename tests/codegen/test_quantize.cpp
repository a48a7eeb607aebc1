// The report's integer runner against the kernels it stands for (bit-exact), and the quantized
// models against their float reference (Q formats and packing: test_qformat.cpp).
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

namespace {

// A small random model: optional recurrent stage (`layers` LSTM or GRU cells) then dense layers
// with the given activations.
qc::ResolvedModel random_model(std::uint64_t seed, int in, int lstm_hidden, const std::vector<int>& outs,
                               const std::vector<qc::Activation>& acts, int bits, qc::Cell cell = qc::Cell::Lstm, int layers = 1) {
  qc::SeededRng rng(seed);
  qc::ResolvedModel m;
  m.spec.name = "t";
  m.spec.input_size = in;
  m.spec.weight_bits = bits;
  m.spec.input_clip = 4.0;
  int width = in;
  for (int k = 0; k < layers && lstm_hidden > 0; ++k) {
    qc::LstmWeights l;
    l.cell = cell;
    l.layer = k;
    l.in = width;
    l.hidden = lstm_hidden;
    l.weight_bits = bits;
    const int rows = l.gate_rows();
    for (int i = 0; i < rows * width; ++i) l.w_ih.push_back(rng.uniform(-0.8, 0.8));
    for (int i = 0; i < rows * lstm_hidden; ++i) l.w_hh.push_back(rng.uniform(-0.8, 0.8));
    for (int i = 0; i < rows; ++i) l.b.push_back(rng.uniform(-0.5, 0.5));
    if (cell == qc::Cell::Gru)  // b_hn on the n rows, zeros on r and z (as resolve_model splits bias_hh)
      for (int i = 0; i < rows; ++i) l.b_hh.push_back(i >= 2 * lstm_hidden ? rng.uniform(-0.5, 0.5) : 0.0);
    m.lstm.push_back(l);
    width = lstm_hidden;
  }
  for (std::size_t k = 0; k < outs.size(); ++k) {
    qc::DenseWeights d;
    d.in = width;
    d.out = outs[k];
    d.activation = acts[k];
    d.weight_bits = bits;
    for (int i = 0; i < d.in * d.out; ++i) d.w.push_back(rng.uniform(-1.0, 1.0) / std::sqrt(static_cast<double>(d.in)) * 2.0);
    for (int i = 0; i < d.out; ++i) d.b.push_back(rng.uniform(-0.3, 0.3));
    d.weight_name = "l" + std::to_string(k) + ".weight";
    d.bias_name = "l" + std::to_string(k) + ".bias";
    m.dense.push_back(d);
    width = d.out;
  }
  m.input_mean.assign(in, 0.1);
  m.input_std.assign(in, 1.5);
  m.output_scale.assign(width, 1.0);
  m.output_offset.assign(width, 0.0);
  return m;
}

qc::Calibration random_calibration(std::uint64_t seed, int width, int sequences, int steps) {
  qc::SeededRng rng(seed);
  qc::Calibration c;
  c.width = width;
  c.sequences.resize(sequences);
  for (auto& s : c.sequences)
    for (int t = 0; t < steps; ++t) {
      std::vector<double> row(width);
      for (auto& v : row) v = 2.0 * rng.normal();
      s.push_back(row);
    }
  return c;
}

template <typename W>
struct PackedDense {
  std::vector<W> w;
  std::vector<std::int64_t> b;
  std::vector<kern::Requant> r;
};

template <int In, int Out, typename W>
PackedDense<W> pack(const qc::QuantMatrix& m, const std::vector<std::int64_t>* bias, const std::vector<kern::Requant>& r) {
  PackedDense<W> p;
  std::vector<W> rm(m.q.begin(), m.q.end());
  p.w.resize(kern::Dense<In, Out, W>::kPackedWeights);
  kern::Dense<In, Out, W>::pack_weights(rm.data(), p.w.data());
  if (bias) p.b = *bias;
  p.r = r;
  return p;
}

template <int In, int Out, typename W>
typename kern::Dense<In, Out, W>::Params params(const PackedDense<W>& p) {
  return {p.w.data(), p.b.empty() ? nullptr : p.b.data(), p.r.data()};
}

template <int F>
void apply(qc::Activation a, kern::q15_t* x, int n) {
  switch (a) {
    case qc::Activation::Elu: kern::activate<kern::Act::Elu, F>(x, n); break;
    case qc::Activation::Relu: kern::activate<kern::Act::Relu, F>(x, n); break;
    case qc::Activation::None: break;
    default: ADD_FAILURE() << "unexpected activation";
  }
}

}  // namespace

// MLP 7 -(elu)-> 6 -(tanh)-> 4 -(sigmoid)-> 3 -(relu)-> 5 -(none)-> 2, int8 and int16.
template <typename W>
void mlp_runner_matches_kernels(int bits) {
  using qc::Activation;
  const auto m = random_model(11 + bits, 7, 0, {6, 4, 3, 5, 2},
                              {Activation::Elu, Activation::Tanh, Activation::Sigmoid, Activation::Relu, Activation::None}, bits);
  qc::FloatModel fm(m);
  const auto calib = random_calibration(5, 7, 1, 64);
  const auto q = qc::quantize_model(fm, calib);
  ASSERT_EQ(q.dense.size(), 5u);
  EXPECT_EQ(q.dense[1].pre_frac, 12) << "tanh input forced to Q3.12";
  EXPECT_EQ(q.dense[1].out_frac, 15);
  EXPECT_EQ(q.dense[2].pre_frac, 12);
  EXPECT_EQ(q.dense[2].in_frac, 15) << "chained from tanh's Q0.15";
  const auto p0 = pack<7, 6, W>(q.dense[0].w, &q.dense[0].bias, q.dense[0].requant);
  const auto p1 = pack<6, 4, W>(q.dense[1].w, &q.dense[1].bias, q.dense[1].requant);
  const auto p2 = pack<4, 3, W>(q.dense[2].w, &q.dense[2].bias, q.dense[2].requant);
  const auto p3 = pack<3, 5, W>(q.dense[3].w, &q.dense[3].bias, q.dense[3].requant);
  const auto p4 = pack<5, 2, W>(q.dense[4].w, &q.dense[4].bias, q.dense[4].requant);
  qc::IntRunner runner(q);
  qc::SeededRng rng(99);
  for (int trial = 0; trial < 200; ++trial) {
    alignas(8) kern::q15_t x[8];
    for (int i = 0; i < 7; ++i) x[i] = static_cast<kern::q15_t>(std::floor(rng.uniform(-32768.0, 32767.0)));
    alignas(8) kern::q15_t a[8], b[8], c[8], d[8], e[8];
    kern::Dense<7, 6, W>::forward(params<7, 6, W>(p0), x, a);
    switch (q.dense[0].pre_frac) {  // ELU's format is a template argument in generated code
#define QFX_CASE(F) case F: apply<F>(Activation::Elu, a, 6); break;
      QFX_CASE(8) QFX_CASE(9) QFX_CASE(10) QFX_CASE(11) QFX_CASE(12) QFX_CASE(13) QFX_CASE(14) QFX_CASE(15)
#undef QFX_CASE
      default: FAIL() << "unexpected format " << q.dense[0].pre_frac;
    }
    kern::Dense<6, 4, W>::forward(params<6, 4, W>(p1), a, b);
    kern::activate<kern::Act::Tanh, 12>(b, 4);
    kern::Dense<4, 3, W>::forward(params<4, 3, W>(p2), b, c);
    kern::activate<kern::Act::Sigmoid, 12>(c, 3);
    kern::Dense<3, 5, W>::forward(params<3, 5, W>(p3), c, d);
    kern::activate<kern::Act::Relu, 0>(d, 5);
    kern::Dense<5, 2, W>::forward(params<5, 2, W>(p4), d, e);
    kern::q15_t got[2];
    runner.forward(x, got);
    ASSERT_EQ(got[0], e[0]) << "trial " << trial;
    ASSERT_EQ(got[1], e[1]) << "trial " << trial;
  }
}

TEST(IntRunner, MlpIsBitExactWithTheKernelsInt8) { mlp_runner_matches_kernels<std::int8_t>(8); }
TEST(IntRunner, MlpIsBitExactWithTheKernelsInt16) { mlp_runner_matches_kernels<std::int16_t>(16); }

template <typename W>
void lstm_runner_matches_kernels(int bits) {
  const auto m = random_model(21 + bits, 6, 5, {3}, {qc::Activation::None}, bits);
  qc::FloatModel fm(m);
  const auto calib = random_calibration(6, 6, 4, 20);
  const auto q = qc::quantize_model(fm, calib);
  ASSERT_EQ(q.lstm.size(), 1u);
  using L = kern::Lstm<6, 5, W>;
  const auto pin = pack<6, 20, W>(q.lstm[0].w_ih, &q.lstm[0].bias, q.lstm[0].requant_ih);
  const auto prec = pack<5, 20, W>(q.lstm[0].w_hh, nullptr, q.lstm[0].requant_hh);
  const auto phead = pack<5, 3, W>(q.dense[0].w, &q.dense[0].bias, q.dense[0].requant);
  const typename L::Params lp{params<6, 20, W>(pin), params<5, 20, W>(prec)};
  typename L::State st;
  st.reset();
  qc::IntRunner runner(q);
  qc::SeededRng rng(5);
  for (int t = 0; t < 300; ++t) {
    if (t == 150) {  // both reset mid-stream: state must clear identically
      st.reset();
      runner.reset();
    }
    alignas(8) kern::q15_t x[8];
    for (int i = 0; i < 6; ++i) x[i] = static_cast<kern::q15_t>(std::floor(rng.uniform(-20000.0, 20000.0)));
    L::step(lp, x, st);
    alignas(8) kern::q15_t y[4];
    kern::Dense<5, 3, W>::forward(params<5, 3, W>(phead), st.h, y);
    kern::q15_t got[3];
    runner.forward(x, got);
    for (int o = 0; o < 3; ++o) ASSERT_EQ(got[o], y[o]) << "step " << t << " output " << o;
  }
}

TEST(IntRunner, LstmIsBitExactWithTheKernelsAcrossStepsInt8) { lstm_runner_matches_kernels<std::int8_t>(8); }
TEST(IntRunner, LstmIsBitExactWithTheKernelsAcrossStepsInt16) { lstm_runner_matches_kernels<std::int16_t>(16); }

// Two stacked recurrent cells 6 -> 5 -> 5 (kernel types C0, C1) and a dense head 5 -> 3:
// codegen's runner against the kernels, every step and across a reset, with the weights as
// codegen quantised and packed them (a GRU's b_hn on the recurrent side, none for an LSTM).
template <typename C0, typename C1, typename W>
void stacked_runner_matches_kernels(const qc::QuantModel& q, std::uint64_t seed) {
  constexpr int R = C0::kGates;
  const auto in0 = pack<6, R, W>(q.lstm[0].w_ih, &q.lstm[0].bias, q.lstm[0].requant_ih);
  const auto rec0 = pack<5, R, W>(q.lstm[0].w_hh, &q.lstm[0].bias_hh, q.lstm[0].requant_hh);
  const auto in1 = pack<5, R, W>(q.lstm[1].w_ih, &q.lstm[1].bias, q.lstm[1].requant_ih);
  const auto rec1 = pack<5, R, W>(q.lstm[1].w_hh, &q.lstm[1].bias_hh, q.lstm[1].requant_hh);
  const auto phead = pack<5, 3, W>(q.dense[0].w, &q.dense[0].bias, q.dense[0].requant);
  const typename C0::Params p0{params<6, R, W>(in0), params<5, R, W>(rec0)};
  const typename C1::Params p1{params<5, R, W>(in1), params<5, R, W>(rec1)};
  typename C0::State s0;
  typename C1::State s1;
  s0.reset();
  s1.reset();
  qc::IntRunner runner(q);
  qc::SeededRng rng(seed);
  int moved = 0;
  for (int t = 0; t < 300; ++t) {
    if (t == 150) {
      s0.reset();
      s1.reset();
      runner.reset();
    }
    alignas(8) kern::q15_t x[8];
    for (int i = 0; i < 6; ++i) x[i] = static_cast<kern::q15_t>(std::floor(rng.uniform(-20000.0, 20000.0)));
    const kern::q15_t before = s1.h[0];
    C0::step(p0, x, s0);
    C1::step(p1, s0.h, s1);
    moved += s1.h[0] != before;
    alignas(8) kern::q15_t y[4];
    kern::Dense<5, 3, W>::forward(params<5, 3, W>(phead), s1.h, y);
    kern::q15_t got[3];
    runner.forward(x, got);
    for (int o = 0; o < 3; ++o) ASSERT_EQ(got[o], y[o]) << "step " << t << " output " << o;
  }
  EXPECT_GT(moved, 250) << "the state must evolve for the comparison to mean something";
}

// Layer 1 of a stacked LSTM with small weights (as PyTorch initialises a stack): layer 0 keeps
// Q3.12 gates / Q4.11 c, layer 1 gets narrower formats from its calibrated ranges, and the
// runner matches kern::Lstm<..., G, C>. The formats are template arguments of the kernel: pick
// the instantiation codegen's choice names.
template <typename W, int G, int C = 11>
void stacked_lstm_cell_format(const qc::QuantModel& q) {
  if constexpr (C <= 15) {
    if (q.lstm[1].cell_frac == C)
      return stacked_runner_matches_kernels<kern::Lstm<6, 5, W>, kern::Lstm<5, 5, W, kern::TableMaths, G, C>, W>(q, 9);
    stacked_lstm_cell_format<W, G, C + 1>(q);
  } else {
    FAIL() << "cell format F = " << q.lstm[1].cell_frac << " outside 11..15";
  }
}
template <typename W, int G = 12>
void stacked_lstm_gate_format(const qc::QuantModel& q) {
  if constexpr (G <= 15) {
    if (q.lstm[1].gate_frac == G) return stacked_lstm_cell_format<W, G>(q);
    stacked_lstm_gate_format<W, G + 1>(q);
  } else {
    FAIL() << "gate format F = " << q.lstm[1].gate_frac << " outside 12..15";
  }
}

template <typename W>
void stacked_lstm_runner_matches_kernels(int bits) {
  auto m = random_model(41 + bits, 6, 5, {3}, {qc::Activation::None}, bits, qc::Cell::Lstm, 2);
  for (auto* w : {&m.lstm[1].w_ih, &m.lstm[1].w_hh, &m.lstm[1].b})
    for (double& v : *w) v *= 0.2;
  qc::FloatModel fm(m);
  const auto calib = random_calibration(8, 6, 4, 20);
  const auto q = qc::quantize_model(fm, calib);
  ASSERT_EQ(q.lstm.size(), 2u);
  EXPECT_EQ(q.lstm[0].gate_frac, 12) << "layer 0 keeps the kernels' default formats";
  EXPECT_EQ(q.lstm[0].cell_frac, 11);
  // Layer 1's formats cover headroom x its calibrated maxima (gate sums and both projections).
  const double gates = std::max({q.lstm[1].gate_range.absmax(), q.lstm[1].gx_range.absmax(), q.lstm[1].gh_range.absmax()});
  EXPECT_EQ(q.lstm[1].gate_frac, std::max(12, qc::choose_frac_bits(gates, m.spec.headroom)));
  EXPECT_EQ(q.lstm[1].cell_frac, std::max(11, qc::choose_frac_bits(q.lstm[1].c_range.absmax(), m.spec.headroom)));
  EXPECT_GT(q.lstm[1].gate_frac, 12) << "small weights: the test must exercise a narrower gate format";
  EXPECT_GT(q.lstm[1].cell_frac, 11);
  std::printf("stacked LSTM int%d: layer 1 gates Q%d.%d (max %.3f), c Q%d.%d (max %.3f)\n", bits, 15 - q.lstm[1].gate_frac,
              q.lstm[1].gate_frac, gates, 15 - q.lstm[1].cell_frac, q.lstm[1].cell_frac, q.lstm[1].c_range.absmax());
  stacked_lstm_gate_format<W>(q);
}

TEST(IntRunner, StackedLstmWithCalibratedFormatsIsBitExactWithTheKernelsInt8) { stacked_lstm_runner_matches_kernels<std::int8_t>(8); }
TEST(IntRunner, StackedLstmWithCalibratedFormatsIsBitExactWithTheKernelsInt16) { stacked_lstm_runner_matches_kernels<std::int16_t>(16); }

template <typename W>
void gru_runner_matches_kernels(int bits) {
  const auto m = random_model(31 + bits, 6, 5, {3}, {qc::Activation::None}, bits, qc::Cell::Gru, 2);
  qc::FloatModel fm(m);
  const auto calib = random_calibration(7, 6, 4, 20);
  const auto q = qc::quantize_model(fm, calib);
  ASSERT_EQ(q.lstm.size(), 2u);
  ASSERT_EQ(q.lstm[0].bias_hh.size(), 15u);
  EXPECT_EQ(q.lstm[0].macs(), 15u * (6 + 5));
  EXPECT_EQ(q.lstm[1].gate_frac, 12) << "GRU layers keep Q3.12";
  stacked_runner_matches_kernels<kern::Gru<6, 5, W>, kern::Gru<5, 5, W>, W>(q, 8);
}

TEST(IntRunner, StackedGruIsBitExactWithTheKernelsAcrossStepsInt8) { gru_runner_matches_kernels<std::int8_t>(8); }
TEST(IntRunner, StackedGruIsBitExactWithTheKernelsAcrossStepsInt16) { gru_runner_matches_kernels<std::int16_t>(16); }

// The GRU kernel (tables, Q3.12 gates) against GruF (float, libm) on the same float weights:
// the kernel's fixed point tracks the reference over a sequence, its gates included.
TEST(Quantize, GruFixedPointTracksTheFloatReferencePerGate) {
  constexpr int kIn = 6, kH = 5;
  const auto m = random_model(41, kIn, kH, {}, {}, 16, qc::Cell::Gru, 1);
  qc::FloatModel fm(m);
  const auto calib = random_calibration(9, kIn, 2, 40);
  const auto q = qc::quantize_model(fm, calib);
  using G = kern::Gru<kIn, kH, std::int16_t>;
  const auto in = pack<kIn, 3 * kH, std::int16_t>(q.lstm[0].w_ih, &q.lstm[0].bias, q.lstm[0].requant_ih);
  const auto rec = pack<kH, 3 * kH, std::int16_t>(q.lstm[0].w_hh, &q.lstm[0].bias_hh, q.lstm[0].requant_hh);
  const G::Params p{params<kIn, 3 * kH, std::int16_t>(in), params<kH, 3 * kH, std::int16_t>(rec)};
  // GruF takes PyTorch's tensors: bias_ih and bias_hh rebuilt from the model's split (b_hh = 0 on r, z).
  const auto& l = m.lstm[0];
  std::vector<float> w_ih(l.w_ih.begin(), l.w_ih.end()), w_hh(l.w_hh.begin(), l.w_hh.end());
  std::vector<float> b_ih(l.b.begin(), l.b.end()), b_hh(l.b_hh.begin(), l.b_hh.end());
  const kern::GruF<kIn, kH>::Params pf{w_ih.data(), w_hh.data(), b_ih.data(), b_hh.data()};
  G::State s;
  kern::GruF<kIn, kH>::State sf;
  s.reset();
  sf.reset();
  G::Gates g;
  kern::GruF<kIn, kH>::Gates gf;
  float worst_h = 0.0f, worst_gate = 0.0f;
  for (const auto& row : calib.sequences[0]) {
    std::vector<float> raw(row.begin(), row.end()), xf(kIn);
    alignas(8) kern::q15_t x[8];
    qc::quantize_input(m, q.input_frac, raw.data(), x);
    for (int i = 0; i < kIn; ++i) xf[i] = static_cast<float>(x[i]) * std::ldexp(1.0f, -q.input_frac);  // the same input
    G::step(p, x, s, &g);
    kern::GruF<kIn, kH>::step(pf, xf.data(), sf, &gf);
    for (int j = 0; j < kH; ++j) {
      worst_h = std::max(worst_h, std::fabs(kern::Q0_15::to_float(s.h[j]) - sf.h[j]));
      worst_gate = std::max({worst_gate, std::fabs(kern::Q0_15::to_float(g.r[j]) - gf.r[j]),
                             std::fabs(kern::Q0_15::to_float(g.z[j]) - gf.z[j]), std::fabs(kern::Q0_15::to_float(g.n[j]) - gf.n[j])});
    }
  }
  std::printf("kern::Gru int16 vs GruF over 40 steps: max |h| diff %.2e, max gate diff %.2e\n", worst_h, worst_gate);
  EXPECT_LT(worst_h, 2e-3);
  EXPECT_LT(worst_gate, 2e-3);
  EXPECT_GT(worst_h, 0.0) << "fixed point is not float: a zero difference means the comparison is vacuous";
}

TEST(Quantize, CalibratedFixedPointTracksTheFloatModel) {
  using qc::Activation;
  for (int bits : {8, 16}) {
    const auto m = random_model(3, 10, 0, {16, 4}, {Activation::Elu, Activation::None}, bits);
    qc::FloatModel fm(m);
    const auto calib = random_calibration(8, 10, 1, 200);
    const auto q = qc::quantize_model(fm, calib);
    qc::IntRunner runner(q);
    double worst = 0.0;
    for (const auto& row : calib.sequences[0]) {
      std::vector<float> raw(row.begin(), row.end());
      std::vector<std::int16_t> xq(10), yq(4);
      qc::quantize_input(m, q.input_frac, raw.data(), xq.data());
      runner.forward(xq.data(), yq.data());
      float y[4];
      qc::dequantize_output(m, q.output_frac(), yq.data(), y);
      std::vector<double> rd(raw.begin(), raw.end());
      double yf[4];
      fm.forward(rd.data(), nullptr, yf);
      for (int o = 0; o < 4; ++o) worst = std::max(worst, std::fabs(y[o] - yf[o]));
    }
    EXPECT_LT(worst, bits == 8 ? 0.05 : 0.005) << bits << "-bit weights";
  }
}

TEST(IntRunner, CountsSaturationOnlyBeyondTheCalibratedRange) {
  using qc::Activation;
  auto m = random_model(4, 6, 0, {8, 3}, {Activation::Relu, Activation::None}, 16);
  m.spec.input_clip = 0.0;
  m.spec.headroom = 1.25;
  qc::FloatModel fm(m);
  const auto calib = random_calibration(9, 6, 1, 100);
  const auto q = qc::quantize_model(fm, calib);
  qc::IntRunner inside(q), outside(q);
  for (const auto& row : calib.sequences[0]) {
    std::vector<float> raw(row.begin(), row.end()), big(row.begin(), row.end());
    for (auto& v : big) v *= 8.0f;
    std::vector<std::int16_t> xq(6), yq(3);
    qc::quantize_input(m, q.input_frac, raw.data(), xq.data());
    inside.forward(xq.data(), yq.data());
    qc::quantize_input(m, q.input_frac, big.data(), xq.data());
    outside.forward(xq.data(), yq.data());
  }
  ASSERT_EQ(inside.saturation().size(), 2u);
  EXPECT_EQ(inside.saturation()[0].total, 800u);
  EXPECT_EQ(inside.saturation()[0].saturated, 0u);
  EXPECT_EQ(inside.saturation()[1].saturated, 0u);
  EXPECT_GT(outside.saturation()[0].saturated + outside.saturation()[1].saturated, 0u);
}
