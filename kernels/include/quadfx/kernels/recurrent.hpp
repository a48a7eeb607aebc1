// What the recurrent cells (lstm.hpp, gru.hpp) share: the two gate projections of one time step.
//
// A cell with G gates of Hidden rows each (LSTM: G = 4, order i, f, g, o; GRU: G = 3, order
// r, z, n, PyTorch's layouts) computes, per gate row k in [0, G*Hidden):
//     gx[k] = requantize(bias_x[k] + sum_i W_ih[k][i] x[i], requant_x[k])   -> Q3.12
//     gh[k] = requantize(bias_h[k] + sum_j W_hh[k][j] h[j], requant_h[k])   -> Q3.12
// with two Dense layers (Dense<In, G*H> and Dense<H, G*H>, packed weights, per-row requant).
// bias_x holds what can be folded on the input side (LSTM: b_ih + b_hh; GRU: b_ih + b_hh on the
// r and z rows, b_in on the n rows); bias_h is nullptr for the LSTM and holds b_hn (zeros on
// the r and z rows) for the GRU, whose n gate multiplies it by r. The two int16 results are
// saturated separately (a gate pre-activation beyond +-8 saturates its sigmoid/tanh anyway).
#pragma once

#include <cstddef>
#include <cstdint>

#include "quadfx/kernels/dense.hpp"
#include "quadfx/kernels/qformat.hpp"

namespace quadfx::kern {

template <int In, int Hidden, int Gates, typename WeightT>
struct GateProjections {
  static_assert(In > 0 && Hidden > 0 && Gates > 0, "recurrent sizes must be positive");
  static constexpr int kIn = In;
  static constexpr int kHidden = Hidden;
  static constexpr int kGates = Gates * Hidden;
  using InputDense = Dense<In, Gates * Hidden, WeightT>;          // W_ih: [G*H][In]
  using RecurrentDense = Dense<Hidden, Gates * Hidden, WeightT>;  // W_hh: [G*H][H]
  static constexpr std::size_t kScratchBytes = 2u * static_cast<std::size_t>(Gates) * Hidden * sizeof(q15_t);
  static constexpr std::size_t kMacs = InputDense::kMacs + RecurrentDense::kMacs;

  struct Params {
    typename InputDense::Params input;          // packed W_ih, input-side bias, requant -> Q3.12
    typename RecurrentDense::Params recurrent;  // packed W_hh, recurrent-side bias or nullptr, requant -> Q3.12
  };

  /// gx = W_ih x + bias_x and gh = W_hh h + bias_h, both in Q3.12 (x and h 4-byte aligned).
  static void project(const Params& p, const q15_t* x, const q15_t* h, q15_t* gx, q15_t* gh) noexcept {
    InputDense::forward(p.input, x, gx);
    RecurrentDense::forward(p.recurrent, h, gh);
  }
};

}  // namespace quadfx::kern
