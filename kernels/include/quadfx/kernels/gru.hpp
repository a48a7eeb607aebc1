// GRU cell, PyTorch convention, one time step per call, caller-owned state.
//
// PyTorch nn.GRU (one layer), rows of weight_ih / weight_hh / bias_ih / bias_hh in the order
// r, z, n ([0,H), [H,2H), [2H,3H)):
//     r = sigmoid(W_ir x + b_ir + W_hr h + b_hr)
//     z = sigmoid(W_iz x + b_iz + W_hz h + b_hz)
//     n = tanh(W_in x + b_in + r * (W_hn h + b_hn))
//     h' = (1 - z) * n + z * h
// Fixed-point formats:
//     x        any Q format chosen by codegen (the input requant absorbs its scale)
//     gate projections gx, gh and pre-activations  Q3.12 ([-8, 8))
//     r, z, n (after activation)  Q0.15            h (State::h)  Q0.15
// Integer maths of step() (projections: recurrent.hpp):
//     gx[k] = Dense<In, 3H>(W_ih, bias = b_ih + b_hh on r, z rows; b_in on n rows)(x)  -> Q3.12
//     gh[k] = Dense<H, 3H>(W_hh, bias = 0 on r, z rows; b_hn on n rows)(h)            -> Q3.12
//     r = sigmoid_q15(sat16(gx_r + gh_r)),  z = sigmoid_q15(sat16(gx_z + gh_z))
//     n = tanh_q15(sat16(gx_n + rounding_rshift(r * gh_n, 15)))        (Q0.15 * Q3.12 -> Q3.12)
//     h'[j] = rounding_rshift((32768 - z) * n + z * h, 15)              (|.| <= 2^30: int32)
// h' is a convex combination of n and h (z in [1, 32767]), so it stays in int16 without a
// saturation. Scratch: 2 * 3H int16 on the stack (kScratchBytes). The state is never touched
// except by step() and reset(): it persists across calls until the caller resets it.
#pragma once

#include <cstdint>

#include "quadfx/kernels/activations.hpp"
#include "quadfx/kernels/qformat.hpp"
#include "quadfx/kernels/recurrent.hpp"

namespace quadfx::kern {

/// The GRU's n-gate pre-activation in Q3.12: gx_n + r * gh_n (gx_n, gh_n Q3.12, r Q0.15).
constexpr q15_t gru_n_preactivation(q15_t gx_n, q15_t gh_n, std::int32_t r_q15) noexcept {
  return sat16(static_cast<std::int32_t>(gx_n) + rounding_rshift(r_q15 * static_cast<std::int32_t>(gh_n), 15));
}
/// The GRU's new hidden value h' = (1 - z) * n + z * h, all Q0.15 (z in [0, 32767]).
constexpr q15_t gru_blend(std::int32_t z_q15, std::int32_t n_q15, q15_t h) noexcept {
  return static_cast<q15_t>(rounding_rshift((32768 - z_q15) * n_q15 + z_q15 * static_cast<std::int32_t>(h), 15));
}

template <int In, int Hidden, typename WeightT, typename Maths = TableMaths>
struct Gru : GateProjections<In, Hidden, 3, WeightT> {
  using Base = GateProjections<In, Hidden, 3, WeightT>;
  using typename Base::Params;  // {input: W_ih, input-side bias; recurrent: W_hh, b_hn bias}

  struct alignas(8) State {
    q15_t h[Hidden];  // Q0.15
    void reset() noexcept {
      for (int j = 0; j < Hidden; ++j) h[j] = 0;
    }
  };

  /// Post-activation gates of the last step, Q0.15 (tests and diagnostics).
  struct Gates {
    q15_t r[Hidden], z[Hidden], n[Hidden];
  };

  /// One time step: reads x (In values, 4-byte aligned) and state, updates state in place.
  static void step(const Params& p, const q15_t* x, State& s, Gates* gates = nullptr) noexcept {
    alignas(8) q15_t gx[Base::kGates];
    alignas(8) q15_t gh[Base::kGates];
    Base::project(p, x, s.h, gx, gh);
    for (int j = 0; j < Hidden; ++j) {
      const std::int32_t rg = Maths::sigmoid(add_sat16(gx[j], gh[j]));
      const std::int32_t zg = Maths::sigmoid(add_sat16(gx[Hidden + j], gh[Hidden + j]));
      const std::int32_t ng = Maths::tanh(gru_n_preactivation(gx[2 * Hidden + j], gh[2 * Hidden + j], rg));
      s.h[j] = gru_blend(zg, ng, s.h[j]);
      if (gates != nullptr) {
        gates->r[j] = static_cast<q15_t>(rg);
        gates->z[j] = static_cast<q15_t>(zg);
        gates->n[j] = static_cast<q15_t>(ng);
      }
    }
  }
};

}  // namespace quadfx::kern
