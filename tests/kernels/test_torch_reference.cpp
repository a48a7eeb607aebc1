// Float references against LibTorch (an independent implementation) on the same weights:
// Linear, ELU, tanh, sigmoid, and LSTM stepped T times vs torch::nn::LSTM over the whole
// sequence (every step's h, the final c, every gate, reset()). Tolerances: 1e-5 absolute on
// layer outputs (values O(1), float32 sums in LibTorch vs double sums here), 1e-6 on
// activations.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <vector>

#include "quadfx/kernels/reference.hpp"

using namespace quadfx::kern;

namespace {
std::vector<float> to_vec(const torch::Tensor& t) {
  auto c = t.detach().to(torch::kFloat32).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}
}  // namespace

TEST(TorchReference, LinearMatchesDenseF) {
  torch::manual_seed(1);
  torch::nn::Linear lin(70, 12);
  const auto w = to_vec(lin->weight), b = to_vec(lin->bias);
  const torch::Tensor x = torch::randn({16, 70}) * 2.0;
  const auto y = to_vec(lin->forward(x));
  const auto xv = to_vec(x);
  for (int n = 0; n < 16; ++n) {
    float out[12];
    DenseF<70, 12>::forward({w.data(), b.data()}, &xv[n * 70], out);
    for (int o = 0; o < 12; ++o) EXPECT_NEAR(out[o], y[n * 12 + o], 1e-5) << n << "," << o;
  }
  // a wide layer too
  torch::nn::Linear big(512, 256);
  const auto wb = to_vec(big->weight), bb = to_vec(big->bias);
  const torch::Tensor xb = torch::randn({1, 512});
  const auto yb = to_vec(big->forward(xb));
  const auto xbv = to_vec(xb);
  static float outb[256];
  DenseF<512, 256>::forward({wb.data(), bb.data()}, xbv.data(), outb);
  for (int o = 0; o < 256; ++o) EXPECT_NEAR(outb[o], yb[o], 1e-5);
}

TEST(TorchReference, ActivationsMatch) {
  const torch::Tensor x = torch::linspace(-12.0, 12.0, 4801);
  const auto xv = to_vec(x);
  const auto elu = to_vec(torch::elu(x)), th = to_vec(torch::tanh(x)), sg = to_vec(torch::sigmoid(x)),
             rl = to_vec(torch::relu(x));
  for (std::size_t i = 0; i < xv.size(); ++i) {
    EXPECT_NEAR(elu_f(xv[i]), elu[i], 1e-6);
    EXPECT_NEAR(tanh_f(xv[i]), th[i], 1e-6);
    EXPECT_NEAR(sigmoid_f(xv[i]), sg[i], 1e-6);
    EXPECT_EQ(relu_f(xv[i]), rl[i]);
  }
  // torch::nn::ELU module (alpha = 1) as the network uses it
  torch::nn::ELU m;
  const auto em = to_vec(m->forward(x));
  for (std::size_t i = 0; i < xv.size(); ++i) EXPECT_NEAR(elu_f(xv[i]), em[i], 1e-6);
}

TEST(TorchReference, LstmStreamingMatchesWholeSequence) {
  constexpr int kIn = 45, kH = 64, kT = 25;
  torch::manual_seed(3);
  torch::nn::LSTM lstm(torch::nn::LSTMOptions(kIn, kH).num_layers(1));
  auto params = lstm->named_parameters();
  const auto w_ih = to_vec(params["weight_ih_l0"]), w_hh = to_vec(params["weight_hh_l0"]);
  const auto b_ih = to_vec(params["bias_ih_l0"]), b_hh = to_vec(params["bias_hh_l0"]);
  ASSERT_EQ(w_ih.size(), static_cast<std::size_t>(4 * kH * kIn));
  const torch::Tensor x = torch::randn({kT, 1, kIn}) * 1.5;  // (seq, batch, feature)
  auto out = lstm->forward(x);
  const auto y = to_vec(std::get<0>(out));                     // (T, 1, H): h at every step
  const auto c_n = to_vec(std::get<1>(std::get<1>(out)));      // final c
  const auto xv = to_vec(x);

  // Gates from LibTorch ops, step by step on LibTorch's own h (i, f, g, o chunks).
  const torch::Tensor Wih = params["weight_ih_l0"].detach(), Whh = params["weight_hh_l0"].detach();
  const torch::Tensor Bsum = (params["bias_ih_l0"] + params["bias_hh_l0"]).detach();
  torch::Tensor h_prev = torch::zeros({kH});

  const LstmF<kIn, kH>::Params p{w_ih.data(), w_hh.data(), b_ih.data(), b_hh.data()};
  LstmF<kIn, kH>::State s;
  LstmF<kIn, kH>::Gates g;
  s.reset();
  double worst_h = 0, worst_gate = 0;
  for (int t = 0; t < kT; ++t) {
    LstmF<kIn, kH>::step(p, &xv[t * kIn], s, &g);
    const torch::Tensor pre = torch::matmul(Wih, x[t][0]) + torch::matmul(Whh, h_prev) + Bsum;
    const auto ch = pre.chunk(4);
    const auto ti = to_vec(torch::sigmoid(ch[0])), tf = to_vec(torch::sigmoid(ch[1])),
               tg = to_vec(torch::tanh(ch[2])), to = to_vec(torch::sigmoid(ch[3]));
    for (int j = 0; j < kH; ++j) {
      worst_h = std::max(worst_h, static_cast<double>(std::fabs(s.h[j] - y[t * kH + j])));
      worst_gate = std::max({worst_gate, static_cast<double>(std::fabs(g.i[j] - ti[j])),
                             static_cast<double>(std::fabs(g.f[j] - tf[j])),
                             static_cast<double>(std::fabs(g.g[j] - tg[j])),
                             static_cast<double>(std::fabs(g.o[j] - to[j]))});
    }
    h_prev = std::get<0>(out)[t][0].detach();
  }
  std::printf("LstmF vs torch::nn::LSTM over %d steps: max |h| diff %.2e, max gate diff %.2e\n", kT, worst_h, worst_gate);
  EXPECT_LT(worst_h, 1e-5);
  EXPECT_LT(worst_gate, 1e-5);
  for (int j = 0; j < kH; ++j) EXPECT_NEAR(s.c[j], c_n[j], 1e-5);

  // reset() clears the state: the first step repeats LibTorch's first output.
  s.reset();
  LstmF<kIn, kH>::step(p, &xv[0], s);
  for (int j = 0; j < kH; ++j) EXPECT_NEAR(s.h[j], y[j], 1e-5);
}
