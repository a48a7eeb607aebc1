// End to end: LibTorch network -> safetensors (project writer) -> quadfx-codegen -> this
// compiled C++. The generated fixed-point models must stay within the error codegen reported
// for them against LibTorch's own outputs; the float model must match LibTorch to 1e-5.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <type_traits>
#include <nlohmann/json.hpp>

#include "quadfx/weights/e2e_gru2_i16.hpp"
#include "quadfx/weights/e2e_gru2_i8.hpp"
#include "quadfx/weights/e2e_gru_i16.hpp"
#include "quadfx/weights/e2e_gru_i8.hpp"
#include "quadfx/weights/e2e_lstm_i16.hpp"
#include "quadfx/weights/e2e_lstm_i8.hpp"
#include "quadfx/weights/e2e_mlp_i16.hpp"
#include "quadfx/weights/e2e_mlp_i8.hpp"
#include "quadfx/weights/e2e_lstm2_i16.hpp"
#include "quadfx/weights/e2e_lstm2_i8.hpp"
#include "quadfx/weights/e2e_nobias_i16.hpp"
#include "quadfx/weights/e2e_nobias_i8.hpp"
#include "quadfx/weights/e2e_policy_bf16_i16.hpp"
#include "quadfx/weights/e2e_policy_bf16_i8.hpp"
#include "quadfx/weights/e2e_fgb_i16.hpp"
#include "quadfx/weights/e2e_head_bias_i16.hpp"
#include "quadfx/weights/e2e_lstm2_default_i16.hpp"
#include "quadfx/weights/e2e_tanh_lin_i16.hpp"
#include "quadfx/weights/e2e_tiny_row_i16.hpp"
#include "quadfx/codegen/quantize.hpp"
#include "quadfx/codegen/float_model.hpp"
#include "quadfx/codegen/safetensors.hpp"
#include "quadfx/kernels/reference.hpp"

namespace qc = quadfx::codegen;

namespace {

// Float model (double) vs LibTorch (float32 kernels): the difference is float32 rounding in
// LibTorch's sums, ~1e-6 for these sizes; 1e-5 absolute is the stated tolerance.
constexpr double kTorchTolerance = 1e-5;

std::string dir() { return QUADFX_E2E_DIR; }

std::vector<double> reported_max_abs(const std::string& name) {
  std::ifstream in(std::string(QUADFX_E2E_GENERATED) + "/" + name + ".report.json");
  EXPECT_TRUE(in.good()) << name;
  const auto j = nlohmann::json::parse(in);
  return j["error"]["max_abs"].get<std::vector<double>>();
}

struct Case {
  std::vector<std::vector<std::vector<float>>> seqs;  // [S][T][in]
  std::vector<std::vector<std::vector<float>>> torch; // [S][T][out]
};

// [N, w] tensors become one sequence of N rows; [S, T, w] become S sequences.
std::vector<std::vector<std::vector<float>>> split(const qc::Tensor& t) {
  const bool seq = t.shape.size() == 3;
  const std::int64_t S = seq ? t.shape[0] : 1, T = seq ? t.shape[1] : t.shape[0], W = t.shape.back();
  std::vector<std::vector<std::vector<float>>> out(static_cast<std::size_t>(S));
  for (std::int64_t s = 0; s < S; ++s)
    for (std::int64_t k = 0; k < T; ++k) {
      const auto b = t.values.begin() + (s * T + k) * W;
      out[static_cast<std::size_t>(s)].emplace_back(b, b + W);
    }
  return out;
}

Case load(const std::string& family, bool heldout) {
  const auto torch = qc::read_safetensors(dir() + "/" + family + ".torch.safetensors");
  Case c;
  if (heldout) {
    c.seqs = split(torch.get("heldout_inputs"));
    c.torch = split(torch.get("heldout_outputs"));
  } else {
    c.seqs = split(qc::read_safetensors(dir() + "/" + family + ".calib.safetensors").get("inputs"));
    c.torch = split(torch.get("calib_outputs"));
  }
  return c;
}

template <typename M, typename = void>
struct StateOf {
  using type = int;
};
template <typename M>
struct StateOf<M, std::void_t<typename M::State>> {
  using type = typename M::State;
};

// rel_bound: max error against LibTorch relative to the output range (the targets:
// 1e-3 with int16 weights, 1e-2 with int8).
template <typename M, bool kRecurrent>
void check_model(const std::string& name, const std::string& family, double rel_bound = -1.0) {
  if (rel_bound < 0.0) rel_bound = name.find("_i8") != std::string::npos ? 1e-2 : 1e-3;
  const auto max_abs = reported_max_abs(name);
  ASSERT_EQ(max_abs.size(), static_cast<std::size_t>(M::kOutputSize));
  const auto fm = qc::load_float_model(dir() + "/" + name + ".spec.json");
  for (bool heldout : {false, true}) {
    const Case c = load(family, heldout);
    double worst_ratio = 0.0, worst_torch = 0.0, worst_err = 0.0;
    std::vector<qc::Range> out_range(static_cast<std::size_t>(M::kOutputSize));
    for (std::size_t s = 0; s < c.seqs.size(); ++s) {
      [[maybe_unused]] typename StateOf<M>::type state{};
      if constexpr (kRecurrent) state.reset();
      auto fstate = fm.make_state();
      for (std::size_t k = 0; k < c.seqs[s].size(); ++k) {
        float y[M::kOutputSize];
        if constexpr (kRecurrent) M::forward_float(c.seqs[s][k].data(), state, y);
        else M::forward_float(c.seqs[s][k].data(), y);
        float yf[M::kOutputSize];
        fm.forward(c.seqs[s][k].data(), &fstate, yf);
        for (int o = 0; o < M::kOutputSize; ++o) {
          const double ref = c.torch[s][k][static_cast<std::size_t>(o)];
          const double err = std::fabs(y[o] - ref);
          // On the calibration set the reported max error bounds the error (plus LibTorch's
          // float rounding); on held-out inputs from the same distribution, twice that.
          const double bound = (heldout ? 2.0 : 1.0) * max_abs[static_cast<std::size_t>(o)] + kTorchTolerance;
          ASSERT_LE(err, bound) << name << (heldout ? " held-out" : " calibration") << " seq " << s << " step " << k << " out " << o;
          worst_ratio = std::max(worst_ratio, err / (max_abs[static_cast<std::size_t>(o)] + 1e-12));
          worst_err = std::max(worst_err, err);
          out_range[static_cast<std::size_t>(o)].add(ref);
          worst_torch = std::max(worst_torch, std::fabs(yf[o] - ref));
          ASSERT_LE(std::fabs(yf[o] - ref), kTorchTolerance) << name << " float model vs LibTorch";
        }
      }
    }
    double span = 0.0;  // the widest output's range: errors are stated relative to it
    for (const auto& r : out_range) span = std::max(span, r.max - r.min);
    std::printf("%s %s: worst error / reported max %.3f, float model vs LibTorch %.2e, "
                "max error vs LibTorch %.3e = %.2e of the output range %.3g\n",
                name.c_str(), heldout ? "held-out   " : "calibration", worst_ratio, worst_torch, worst_err, worst_err / span, span);
    EXPECT_LE(worst_err / span, rel_bound) << name << ": max error relative to the output range";
  }
}

}  // namespace

TEST(EndToEnd, Mlp70x512x256x128x12Int8) { check_model<quadfx::weights::e2e_mlp_i8::Model, false>("e2e_mlp_i8", "e2e_mlp"); }
TEST(EndToEnd, Mlp70x512x256x128x12Int16) { check_model<quadfx::weights::e2e_mlp_i16::Model, false>("e2e_mlp_i16", "e2e_mlp"); }
TEST(EndToEnd, Lstm45x64Int16) { check_model<quadfx::weights::e2e_lstm_i16::Model, true>("e2e_lstm_i16", "e2e_lstm"); }
TEST(EndToEnd, Lstm45x64Int8) { check_model<quadfx::weights::e2e_lstm_i8::Model, true>("e2e_lstm_i8", "e2e_lstm"); }

// The second layer's gates (+-0.5), c (+-0.4) and h (+-0.2, the output range) are small here
// (PyTorch's default init). With the kernels' default Q3.12 gates and Q4.11 c its absolute error
// stayed near one layer's (3e-4), 1.5e-3 / 1.8e-3 of the output range; codegen gives layers k >= 1
// formats from their calibrated ranges (here Q0.15 gates and c), which this 1e-3 bound checks.
TEST(EndToEnd, StackedLstm45x64x64Int16) {
  check_model<quadfx::weights::e2e_lstm2_i16::Model, true>("e2e_lstm2_i16", "e2e_lstm2");
}
TEST(EndToEnd, StackedLstm45x64x64Int8) { check_model<quadfx::weights::e2e_lstm2_i8::Model, true>("e2e_lstm2_i8", "e2e_lstm2"); }
TEST(EndToEnd, Gru45x64Int16) { check_model<quadfx::weights::e2e_gru_i16::Model, true>("e2e_gru_i16", "e2e_gru"); }
TEST(EndToEnd, Gru45x64Int8) { check_model<quadfx::weights::e2e_gru_i8::Model, true>("e2e_gru_i8", "e2e_gru"); }
TEST(EndToEnd, StackedGru45x64x64Int16) { check_model<quadfx::weights::e2e_gru2_i16::Model, true>("e2e_gru2_i16", "e2e_gru2"); }
TEST(EndToEnd, StackedGru45x64x64Int8) { check_model<quadfx::weights::e2e_gru2_i8::Model, true>("e2e_gru2_i8", "e2e_gru2"); }
TEST(EndToEnd, BiasFreeMlpInt16) { check_model<quadfx::weights::e2e_nobias_i16::Model, false>("e2e_nobias_i16", "e2e_nobias"); }
TEST(EndToEnd, BiasFreeMlpInt8) { check_model<quadfx::weights::e2e_nobias_i8::Model, false>("e2e_nobias_i8", "e2e_nobias"); }
TEST(EndToEnd, ShippedPolicyInBf16Int16) {
  check_model<quadfx::weights::e2e_policy_bf16_i16::Model, false>("e2e_policy_bf16_i16", "e2e_policy_bf16");
}
TEST(EndToEnd, ShippedPolicyInBf16Int8) {
  check_model<quadfx::weights::e2e_policy_bf16_i8::Model, false>("e2e_policy_bf16_i8", "e2e_policy_bf16");
}

// Model::saturations() counts exactly what codegen's integer runner counts (inputs at the rails,
// LSTM cell states / GRU hidden states at the rails), on the calibration sequences and on inputs
// 50x too large.
template <typename M>
void check_saturation_counter(const std::string& name, const std::string& family) {
  const auto fm = qc::load_float_model(dir() + "/" + name + ".spec.json");
  const auto calib = qc::read_calibration(dir() + "/" + family + ".calib.safetensors", M::kInputSize, true);
  const auto q = qc::quantize_model(fm, calib);
  std::uint32_t total_small = 0, total_big = 0, net_big = 0;
  for (double gain : {1.0, 50.0}) {
    for (const auto& seq : calib.sequences) {
      typename M::State state;
      state.reset();
      qc::IntRunner runner(q);
      for (const auto& row : seq) {
        std::vector<float> raw(row.begin(), row.end());
        for (auto& v : raw) v = static_cast<float>(v * gain);
        float y[M::kOutputSize];
        M::forward_float(raw.data(), state, y);
        std::vector<std::int16_t> xq(M::kInputSize), yq(M::kOutputSize);
        const std::uint32_t in_rails = qc::quantize_input(fm.model(), q.input_frac, raw.data(), xq.data());
        runner.forward(xq.data(), yq.data());
        ASSERT_EQ(M::saturations(), in_rails + runner.last_call_saturations());
        (gain > 1.0 ? total_big : total_small) += M::saturations();
        if (gain > 1.0) net_big += runner.last_call_saturations();
      }
    }
  }
  std::printf("%s saturations over the calibration set: %u; with inputs x50: %u (%u in the network)\n", name.c_str(), total_small,
              total_big, net_big);
  EXPECT_GT(total_big, total_small + 1000u);
}

TEST(EndToEnd, SaturationCounterMatchesTheIntegerRunner) {
  check_saturation_counter<quadfx::weights::e2e_lstm2_i16::Model>("e2e_lstm2_i16", "e2e_lstm2");
}
TEST(EndToEnd, GruSaturationCounterMatchesTheIntegerRunner) {
  check_saturation_counter<quadfx::weights::e2e_gru_i16::Model>("e2e_gru_i16", "e2e_gru");
}

namespace {

std::vector<float> floats(const qc::Tensor& t) { return std::vector<float>(t.values.begin(), t.values.end()); }

// |a[offset + j] - row t of b| over the row.
template <typename V>
double row_diff(const V& a, std::size_t offset, const qc::Tensor& b, std::size_t t) {
  const std::size_t w = static_cast<std::size_t>(b.shape.back());
  double m = 0.0;
  for (std::size_t j = 0; j < w; ++j) m = std::max(m, std::fabs(static_cast<double>(a[offset + j]) - b.values[t * w + j]));
  return m;
}

// codegen's float model gate by gate against LibTorch's (e2e_<family>.gates.safetensors: the
// exporter's r, z, n pre-activations of every layer from LibTorch's ops, and nn.GRU's output).
void check_float_model_gates(const std::string& spec, const std::string& family, int layers) {
  const auto fm = qc::load_float_model(dir() + "/" + spec + ".spec.json");
  const auto ref = qc::read_safetensors(dir() + "/" + family + ".gates.safetensors");
  const qc::Tensor& x = ref.get("inputs");
  auto state = fm.make_state();
  qc::Trace tr;
  double worst_pre = 0.0, worst_h = 0.0;
  for (std::size_t t = 0; t < static_cast<std::size_t>(x.shape[0]); ++t) {
    std::vector<double> y(64);
    fm.forward_normalised(&x.values[t * 45], &state, y.data(), &tr);
    for (int k = 0; k < layers; ++k) {
      const std::string sfx = "_l" + std::to_string(k);
      const auto& pre = tr.lstm_gates[static_cast<std::size_t>(k)];
      worst_pre = std::max({worst_pre, row_diff(pre, 0, ref.get("r_pre" + sfx), t), row_diff(pre, 64, ref.get("z_pre" + sfx), t),
                            row_diff(pre, 128, ref.get("n_pre" + sfx), t)});
      worst_h = std::max(worst_h, row_diff(tr.lstm_h[static_cast<std::size_t>(k)], 0, ref.get("h" + sfx), t));
    }
    worst_h = std::max(worst_h, row_diff(y, 0, ref.get("output"), t));
  }
  std::printf("%s float model vs LibTorch over %lld steps, %d layer(s): max gate pre-activation diff %.2e, max |h| diff %.2e\n",
              spec.c_str(), static_cast<long long>(x.shape[0]), layers, worst_pre, worst_h);
  EXPECT_LT(worst_pre, kTorchTolerance);
  EXPECT_LT(worst_h, kTorchTolerance);
}

}  // namespace

// kern::GruF (the kernels' float reference) on nn.GRU's tensors: r, z, n and h at every step
// against LibTorch's, and reset() repeating LibTorch's first step.
TEST(EndToEnd, GruFloatReferenceMatchesLibTorchPerGate) {
  const auto w = qc::read_safetensors(dir() + "/e2e_gru.safetensors");
  const auto ref = qc::read_safetensors(dir() + "/e2e_gru.gates.safetensors");
  const auto w_ih = floats(w.get("weight_ih_l0")), w_hh = floats(w.get("weight_hh_l0"));
  const auto b_ih = floats(w.get("bias_ih_l0")), b_hh = floats(w.get("bias_hh_l0"));
  const auto x = floats(ref.get("inputs"));
  using G = quadfx::kern::GruF<45, 64>;
  const G::Params p{w_ih.data(), w_hh.data(), b_ih.data(), b_hh.data()};
  G::State s;
  G::Gates g;
  s.reset();
  double worst_gate = 0.0, worst_h = 0.0;
  const std::size_t steps = x.size() / 45;
  for (std::size_t t = 0; t < steps; ++t) {
    G::step(p, &x[t * 45], s, &g);
    worst_gate = std::max({worst_gate, row_diff(g.r, 0, ref.get("r_l0"), t), row_diff(g.z, 0, ref.get("z_l0"), t),
                           row_diff(g.n, 0, ref.get("n_l0"), t)});
    worst_h = std::max(worst_h, row_diff(s.h, 0, ref.get("output"), t));
  }
  std::printf("GruF vs torch::nn::GRU over %zu steps: max gate (r, z, n) diff %.2e, max |h| diff %.2e\n", steps, worst_gate, worst_h);
  EXPECT_LT(worst_gate, kTorchTolerance);
  EXPECT_LT(worst_h, kTorchTolerance);
  s.reset();
  G::step(p, &x[0], s);
  EXPECT_LT(row_diff(s.h, 0, ref.get("output"), 0), kTorchTolerance);
}

TEST(EndToEnd, GruFloatModelMatchesLibTorchPerGate) { check_float_model_gates("e2e_gru_i16", "e2e_gru", 1); }
TEST(EndToEnd, StackedGruFloatModelMatchesLibTorchPerGate) { check_float_model_gates("e2e_gru2_i16", "e2e_gru2", 2); }

TEST(EndToEnd, ReportedErrorsAreSmall) {
  // Sanity on the reports themselves: int16 weights are at least as accurate as int8.
  const auto a = reported_max_abs("e2e_mlp_i8"), b = reported_max_abs("e2e_mlp_i16");
  double wa = 0, wb = 0;
  for (double v : a) wa = std::max(wa, v);
  for (double v : b) wb = std::max(wb, v);
  EXPECT_LT(wb, wa);
  EXPECT_LT(wa, 0.02);
}

// ---- biases beyond int32 at the accumulator scale (the int64 bias; refused before it) ----

namespace {
// The largest |value| in the generated source's ...Bias[] arrays.
double max_generated_bias(const std::string& name) {
  std::ifstream in(std::string(QUADFX_E2E_GENERATED) + "/quadfx/weights/" + name + ".cpp");
  EXPECT_TRUE(in.good()) << name;
  std::string line;
  bool in_bias = false;
  double mx = 0.0;
  while (std::getline(in, line)) {
    if (line.find("std::int64_t ") != std::string::npos && line.find("Bias[") != std::string::npos) {
      in_bias = true;
      continue;
    }
    if (!in_bias) continue;
    if (line.find("};") != std::string::npos) {
      in_bias = false;
      continue;
    }
    std::size_t pos = 0;
    while (pos < line.size()) {
      std::size_t used = 0;
      const auto c = line.find_first_of("-0123456789", pos);
      if (c == std::string::npos) break;
      mx = std::max(mx, std::fabs(std::stod(line.substr(c), &used)));
      pos = c + used;
    }
  }
  return mx;
}

template <typename M, bool kRecurrent>
void check_wide_bias_model(const std::string& name, const std::string& family) {
  const double mx = max_generated_bias(name);
  std::printf("%s: largest bias %.3g at its accumulator scale (int32 max 2.15e+09)\n", name.c_str(), mx);
  EXPECT_GT(mx, 2147483647.0) << name << ": the case must need more than an int32 bias";
  check_model<M, kRecurrent>(name, family);
}
}  // namespace

TEST(EndToEnd, ForgetGateBias1StackedLstmInt16) {
  check_wide_bias_model<quadfx::weights::e2e_fgb_i16::Model, true>("e2e_fgb_i16", "e2e_fgb");
}
TEST(EndToEnd, LstmWithHeadBias03Int16) {
  check_wide_bias_model<quadfx::weights::e2e_head_bias_i16::Model, true>("e2e_head_bias_i16", "e2e_head_bias");
}
TEST(EndToEnd, TanhThenLinear1x1W01B025Int16) {
  check_wide_bias_model<quadfx::weights::e2e_tanh_lin_i16::Model, false>("e2e_tanh_lin_i16", "e2e_tanh_lin");
}
TEST(EndToEnd, RowOfTinyWeightsWithBias05Int16) {
  check_wide_bias_model<quadfx::weights::e2e_tiny_row_i16::Model, false>("e2e_tiny_row_i16", "e2e_tiny_row");
}
TEST(EndToEnd, DefaultInitStackedLstmWithLargeLayer1BiasInt16) {
  check_wide_bias_model<quadfx::weights::e2e_lstm2_default_i16::Model, true>("e2e_lstm2_default_i16", "e2e_lstm2_default");
}
