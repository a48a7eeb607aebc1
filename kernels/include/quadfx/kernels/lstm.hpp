// LSTM cell, PyTorch convention, one time step per call, caller-owned state.
//
// PyTorch nn.LSTM (one layer): gates = W_ih x + b_ih + W_hh h + b_hh, split in the order
// i, f, g, o (rows [0,H), [H,2H), [2H,3H), [3H,4H)):
//     i = sigmoid(.), f = sigmoid(.), g = tanh(.), o = sigmoid(.)
//     c' = f * c + i * g,   h' = o * tanh(c')
// Fixed-point formats:
//     x        any Q format chosen by codegen (the input requant absorbs its scale)
//     gate pre-activations  Q3.12 ([-8, 8))      i, f, g, o (after activation)  Q0.15
//     c  (State::c)         Q4.11 ([-16, 16))    h  (State::h)                  Q0.15
// Integer maths of step():
//     gx[k] = Dense<In, 4H>(W_ih, bias = b_ih + b_hh folded offline, requant -> Q3.12)(x)
//     gh[k] = Dense<H, 4H>(W_hh, bias none, requant -> Q3.12)(h)     (recurrent.hpp)
//     pre[k] = sat16(gx[k] + gh[k])
//     c'[j]  = sat16(rounding_rshift(16 * f*c + i*g, 19))            (Q0.15*Q4.11*16, Q0.15*Q0.15)
//     h'[j]  = rounding_rshift(o * tanh_q15(sat16(2 * c'[j])), 15)   (c' to Q3.12 for tanh)
// Both requants are per gate row (4H each); the two int16 partial results are each
// saturated to Q3.12 before the add (a pre-activation beyond +-8 saturates the gate anyway).
// Scratch: 2 * 4H int16 on the stack (kScratchBytes). The state is never touched except by
// step() and reset(): it persists across calls until the caller resets it.
#pragma once

#include <cstdint>

#include "quadfx/kernels/activations.hpp"
#include "quadfx/kernels/qformat.hpp"
#include "quadfx/kernels/recurrent.hpp"

namespace quadfx::kern {

template <int In, int Hidden, typename WeightT, typename Maths = TableMaths>
struct Lstm : GateProjections<In, Hidden, 4, WeightT> {
  using Base = GateProjections<In, Hidden, 4, WeightT>;
  using typename Base::Params;  // {input: W_ih, folded bias; recurrent: W_hh, bias nullptr}

  struct alignas(8) State {
    q15_t h[Hidden];  // Q0.15
    q15_t c[Hidden];  // Q4.11
    void reset() noexcept {
      for (int j = 0; j < Hidden; ++j) {
        h[j] = 0;
        c[j] = 0;
      }
    }
  };

  /// Post-activation gates of the last step, Q0.15 (tests and diagnostics).
  struct Gates {
    q15_t i[Hidden], f[Hidden], g[Hidden], o[Hidden];
  };

  /// One time step: reads x (In values, 4-byte aligned) and state, updates state in place.
  static void step(const Params& p, const q15_t* x, State& s, Gates* gates = nullptr) noexcept {
    alignas(8) q15_t gx[Base::kGates];
    alignas(8) q15_t gh[Base::kGates];
    Base::project(p, x, s.h, gx, gh);
    for (int j = 0; j < Hidden; ++j) {
      const std::int32_t ig = Maths::sigmoid(add_sat16(gx[j], gh[j]));
      const std::int32_t fg = Maths::sigmoid(add_sat16(gx[Hidden + j], gh[Hidden + j]));
      const std::int32_t gg = Maths::tanh(add_sat16(gx[2 * Hidden + j], gh[2 * Hidden + j]));
      const std::int32_t og = Maths::sigmoid(add_sat16(gx[3 * Hidden + j], gh[3 * Hidden + j]));
      const std::int64_t sum = std::int64_t{16} * (fg * static_cast<std::int32_t>(s.c[j])) +
                               static_cast<std::int64_t>(ig * gg);
      const q15_t c_new = sat16(rounding_rshift(sum, 19));
      const std::int32_t t = Maths::tanh(shl_sat16(c_new, 1));
      s.c[j] = c_new;
      s.h[j] = static_cast<q15_t>(rounding_rshift(og * t, 15));
      if (gates != nullptr) {
        gates->i[j] = static_cast<q15_t>(ig);
        gates->f[j] = static_cast<q15_t>(fg);
        gates->g[j] = static_cast<q15_t>(gg);
        gates->o[j] = static_cast<q15_t>(og);
      }
    }
  }
};

}  // namespace quadfx::kern
