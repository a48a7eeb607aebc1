// Float reference of every kernel, same shapes, PyTorch layouts (unpacked, row-major).
// Used by tests (against LibTorch and against the fixed-point kernels), by codegen (float vs
// fixed error) and by the simulator's --float mode. Not for the control loop on the board.
//
//   DenseF<In, Out>  out = W in + b, W [Out][In] row-major, b [Out] (nullptr = 0);
//                    sums in double, result rounded to float.
//   elu_f, tanh_f, sigmoid_f, relu_f; activate_f<Act>(x, n) in place.
//   LstmF<In, H>     nn.LSTM one layer, weight_ih [4H][In], weight_hh [4H][H], bias_ih [4H],
//                    bias_hh [4H], gate order i, f, g, o; caller-owned State with reset().
//   GruF<In, H>      nn.GRU one layer, weight_ih [3H][In], weight_hh [3H][H], bias_ih [3H],
//                    bias_hh [3H], gate order r, z, n; n = tanh(W_in x + b_in + r (W_hn h + b_hn)),
//                    h' = (1 - z) n + z h; caller-owned State with reset().
//   FloatMaths       maths provider for the integer kernels: libm on the dequantised input,
//                    rounded half up to Q0.15 (isolates table error in tests).
#pragma once

#include <cmath>
#include <cstdint>

#include "quadfx/kernels/activations.hpp"
#include "quadfx/kernels/qformat.hpp"

namespace quadfx::kern {

inline float elu_f(float x) noexcept { return x > 0.0f ? x : std::expm1(x); }
inline float tanh_f(float x) noexcept { return std::tanh(x); }
inline float sigmoid_f(float x) noexcept { return 1.0f / (1.0f + std::exp(-x)); }
inline float relu_f(float x) noexcept { return x > 0.0f ? x : 0.0f; }

template <Act A>
inline void activate_f(float* x, int n) noexcept {
  for (int i = 0; i < n; ++i) {
    if constexpr (A == Act::Relu) x[i] = relu_f(x[i]);
    else if constexpr (A == Act::Elu) x[i] = elu_f(x[i]);
    else if constexpr (A == Act::Tanh) x[i] = tanh_f(x[i]);
    else if constexpr (A == Act::Sigmoid) x[i] = sigmoid_f(x[i]);
  }
}

template <int In, int Out>
struct DenseF {
  static constexpr int kIn = In;
  static constexpr int kOut = Out;
  struct Params {
    const float* weights;  // [Out][In] row-major (PyTorch Linear.weight)
    const float* bias;     // [Out] or nullptr
  };
  static void forward(const Params& p, const float* in, float* out) noexcept {
    for (int o = 0; o < Out; ++o) {
      double acc = p.bias != nullptr ? static_cast<double>(p.bias[o]) : 0.0;
      const float* w = p.weights + static_cast<long>(o) * In;
      for (int i = 0; i < In; ++i) acc += static_cast<double>(w[i]) * static_cast<double>(in[i]);
      out[o] = static_cast<float>(acc);
    }
  }
};

template <int In, int Hidden>
struct LstmF {
  static constexpr int kIn = In;
  static constexpr int kHidden = Hidden;
  struct Params {
    const float* weight_ih;  // [4H][In]
    const float* weight_hh;  // [4H][H]
    const float* bias_ih;    // [4H] or nullptr
    const float* bias_hh;    // [4H] or nullptr
  };
  struct State {
    float h[Hidden];
    float c[Hidden];
    void reset() noexcept {
      for (int j = 0; j < Hidden; ++j) h[j] = c[j] = 0.0f;
    }
  };
  struct Gates {
    float i[Hidden], f[Hidden], g[Hidden], o[Hidden];
  };
  static void step(const Params& p, const float* x, State& s, Gates* gates = nullptr) noexcept {
    float pre[4 * Hidden];
    for (int k = 0; k < 4 * Hidden; ++k) {
      double acc = 0.0;
      if (p.bias_ih != nullptr) acc += p.bias_ih[k];
      if (p.bias_hh != nullptr) acc += p.bias_hh[k];
      const float* wi = p.weight_ih + static_cast<long>(k) * In;
      for (int i = 0; i < In; ++i) acc += static_cast<double>(wi[i]) * x[i];
      const float* wh = p.weight_hh + static_cast<long>(k) * Hidden;
      for (int j = 0; j < Hidden; ++j) acc += static_cast<double>(wh[j]) * s.h[j];
      pre[k] = static_cast<float>(acc);
    }
    for (int j = 0; j < Hidden; ++j) {
      const float ig = sigmoid_f(pre[j]);
      const float fg = sigmoid_f(pre[Hidden + j]);
      const float gg = tanh_f(pre[2 * Hidden + j]);
      const float og = sigmoid_f(pre[3 * Hidden + j]);
      s.c[j] = fg * s.c[j] + ig * gg;
      s.h[j] = og * tanh_f(s.c[j]);
      if (gates != nullptr) {
        gates->i[j] = ig;
        gates->f[j] = fg;
        gates->g[j] = gg;
        gates->o[j] = og;
      }
    }
  }
};

template <int In, int Hidden>
struct GruF {
  static constexpr int kIn = In;
  static constexpr int kHidden = Hidden;
  struct Params {
    const float* weight_ih;  // [3H][In]
    const float* weight_hh;  // [3H][H]
    const float* bias_ih;    // [3H] or nullptr
    const float* bias_hh;    // [3H] or nullptr
  };
  struct State {
    float h[Hidden];
    void reset() noexcept {
      for (int j = 0; j < Hidden; ++j) h[j] = 0.0f;
    }
  };
  struct Gates {
    float r[Hidden], z[Hidden], n[Hidden];
  };
  static void step(const Params& p, const float* x, State& s, Gates* gates = nullptr) noexcept {
    double gx[3 * Hidden], gh[3 * Hidden];
    for (int k = 0; k < 3 * Hidden; ++k) {
      double ax = p.bias_ih != nullptr ? static_cast<double>(p.bias_ih[k]) : 0.0;
      double ah = p.bias_hh != nullptr ? static_cast<double>(p.bias_hh[k]) : 0.0;
      const float* wi = p.weight_ih + static_cast<long>(k) * In;
      for (int i = 0; i < In; ++i) ax += static_cast<double>(wi[i]) * x[i];
      const float* wh = p.weight_hh + static_cast<long>(k) * Hidden;
      for (int j = 0; j < Hidden; ++j) ah += static_cast<double>(wh[j]) * s.h[j];
      gx[k] = ax;
      gh[k] = ah;
    }
    for (int j = 0; j < Hidden; ++j) {
      const float rg = sigmoid_f(static_cast<float>(gx[j] + gh[j]));
      const float zg = sigmoid_f(static_cast<float>(gx[Hidden + j] + gh[Hidden + j]));
      const float ng = tanh_f(static_cast<float>(gx[2 * Hidden + j] + rg * gh[2 * Hidden + j]));
      s.h[j] = (1.0f - zg) * ng + zg * s.h[j];
      if (gates != nullptr) {
        gates->r[j] = rg;
        gates->z[j] = zg;
        gates->n[j] = ng;
      }
    }
  }
};

/// Maths provider computing with libm and rounding half up to Q0.15 / the tensor's format.
struct FloatMaths {
  static q15_t tanh(q15_t x_q3_12) noexcept { return tanh_from<12>(x_q3_12); }
  static q15_t sigmoid(q15_t x_q3_12) noexcept { return sigmoid_from<12>(x_q3_12); }
  template <int InFrac>
  static q15_t tanh_from(q15_t x) noexcept {
    return detail::to_q15_round(std::tanh(std::ldexp(static_cast<double>(x), -InFrac)));
  }
  template <int InFrac>
  static q15_t sigmoid_from(q15_t x) noexcept {
    return detail::to_q15_round(1.0 / (1.0 + std::exp(-std::ldexp(static_cast<double>(x), -InFrac))));
  }
  template <int FracBits>
  static q15_t elu(q15_t x) noexcept {
    if (x > 0) return x;
    const double v = std::expm1(static_cast<double>(x) / static_cast<double>(1L << FracBits));
    const double s = std::floor(v * static_cast<double>(1L << FracBits) + 0.5);
    return sat16(static_cast<std::int32_t>(s));
  }
};

}  // namespace quadfx::kern
