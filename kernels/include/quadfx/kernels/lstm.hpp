// LSTM cell, PyTorch convention, one time step per call, caller-owned state.
//
// PyTorch nn.LSTM (one layer): gates = W_ih x + b_ih + W_hh h + b_hh, split in the order
// i, f, g, o (rows [0,H), [H,2H), [2H,3H), [3H,4H)):
//     i = sigmoid(.), f = sigmoid(.), g = tanh(.), o = sigmoid(.)
//     c' = f * c + i * g,   h' = o * tanh(c')
// Fixed-point formats (G = GateFrac, C = CellFrac template arguments; defaults G = 12, C = 11):
//     x        any Q format chosen by codegen (the input requant absorbs its scale)
//     gate pre-activations  Q(15-G).G: Q3.12 ([-8, 8)) by default, up to Q0.15 ([-1, 1))
//     i, f, g, o (after activation)  Q0.15
//     c  (State::c)         Q(15-C).C: Q4.11 ([-16, 16)) by default, C in [0, 15]
//     h  (State::h)         Q0.15
// Codegen keeps the defaults for a single LSTM and the first layer of a stack and gives the
// later layers of a stack, whose gates and cell states are small, G and C from their
// calibrated ranges.
// Integer maths of step():
//     gx[k] = Dense<In, 4H>(W_ih, bias = b_ih + b_hh folded offline, requant -> Q(15-G).G)(x)
//     gh[k] = Dense<H, 4H>(W_hh, bias none, requant -> Q(15-G).G)(h)     (recurrent.hpp)
//     pre[k] = sat16(gx[k] + gh[k]); i, f, o = sigmoid_q15_from<G>(pre), g = tanh_q15_from<G>(pre)
//     c'[j]  = sat16(rounding_rshift(2^(15-C) * f*c + i*g, 30 - C))  (Q0.15*Q(15-C).C, Q0.15*Q0.15)
//              (C = 11: rounding_rshift(16 * f*c + i*g, 19)), evaluated in 32 bits (cell_update)
//     h'[j]  = rounding_rshift(o * tanh(c'[j]), 15), tanh on c' in Q3.12 (sat16(2^(12-C) c') for
//              C < 12; C = 11: sat16(2 c')) or on c' as it is (tanh_q15_from<C> for C >= 12)
// Both requants are per gate row (4H each); the two int16 partial results are each
// saturated to the gate format before the add (with Q3.12, a pre-activation beyond +-8
// saturates the gate anyway; codegen chooses a narrower G only when the calibrated
// projections fit it with headroom).
// Scratch: 2 * 4H int16 on the stack (kScratchBytes). The state is never touched except by
// step() and reset(): it persists across calls until the caller resets it.
#pragma once

#include <cstdint>
#include <type_traits>

#include "quadfx/kernels/activations.hpp"
#include "quadfx/kernels/qformat.hpp"
#include "quadfx/kernels/recurrent.hpp"

namespace quadfx::kern {

/// The default formats: gate pre-activations Q3.12 (the tables' input), cell state Q4.11.
inline constexpr int kLstmDefaultGateFrac = 12;
inline constexpr int kLstmDefaultCellFrac = 11;

template <int In, int Hidden, typename WeightT, typename Maths = TableMaths, int GateFrac = kLstmDefaultGateFrac,
          int CellFrac = kLstmDefaultCellFrac>
struct Lstm : GateProjections<In, Hidden, 4, WeightT> {
  static_assert(GateFrac >= 12 && GateFrac <= 15, "LSTM gate pre-activations in Q3.12 .. Q0.15 (the tables' inputs)");
  static_assert(CellFrac >= 0 && CellFrac <= 15, "LSTM cell state format Q15.0 .. Q0.15");
  using Base = GateProjections<In, Hidden, 4, WeightT>;
  using typename Base::Params;  // {input: W_ih, folded bias; recurrent: W_hh, bias nullptr}
  static constexpr int kGateFrac = GateFrac;
  static constexpr int kCellFrac = CellFrac;

  struct alignas(8) State {
    q15_t h[Hidden];  // Q0.15
    q15_t c[Hidden];  // Q(15-CellFrac).CellFrac (Q4.11 by default)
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

  /// tanh of a cell value: the table on Q3.12 (c shifted up, saturating) or on c itself.
  static constexpr q15_t cell_tanh(q15_t c) noexcept {
    if constexpr (CellFrac >= 12) return Maths::template tanh_from<CellFrac>(c);
    else return Maths::tanh(shl_sat16(c, 12 - CellFrac));
  }

  /// c' = sat16(rounding_rshift(2^(15-C) f c + i g, 30 - C)) in 32 bits: with k = 15 - C and
  /// i g = 2^k q + r (q = i g >> k, 0 <= r < 2^k), floor((2^k (f c + q + 2^14) + r) / 2^(15+k))
  /// = floor((f c + q + 2^14) / 2^15), and |f c| + |q| + 2^14 < 2^31 (f, i in [0, 32767],
  /// |g| <= 32767, c >= -32768). f, ig = i * g: the gates' products.
  static constexpr q15_t cell_update(std::int32_t f, q15_t c, std::int32_t ig) noexcept {
    return sat16(static_cast<std::int32_t>((f * static_cast<std::int32_t>(c) + (ig >> (15 - CellFrac)) + (1 << 14)) >> 15));
  }

#if QUADFX_ACTIVATIONS_MVE
  /// The MVE cell (8 units per pass) covers the table maths on Q3.12 gates with C <= 12 and H a
  /// multiple of 8; anything else (and a step that reports its gates) runs the scalar loop.
  static constexpr bool kMveCell =
      std::is_same_v<Maths, TableMaths> && GateFrac == 12 && CellFrac <= 12 && Hidden % 8 == 0;

  /// The gates, c' and h' of step() for 8 units at a time, the same integers: the pre-
  /// activations by VQADD, the tables by table_q15_mve, the products in 32-bit lanes (even and
  /// odd lanes apart: VMULLB / VMULLT), c' and h' rounded, shifted and narrowed in one step each
  /// (VQRSHRN, saturating: sat16; VRSHRN for h', which fits).
  static void cell_mve(const q15_t* gx, const q15_t* gh, State& s) noexcept {
    static_assert(kMveCell, "cell_mve: table maths, Q3.12 gates, C <= 12, H % 8 == 0");
    constexpr int H = Hidden;
    for (int j = 0; j < H; j += 8) {
      const int16x8_t ig = table_q15_mve<true>(vqaddq_s16(vld1q_s16(gx + j), vld1q_s16(gh + j)));
      const int16x8_t fg = table_q15_mve<true>(vqaddq_s16(vld1q_s16(gx + H + j), vld1q_s16(gh + H + j)));
      const int16x8_t gg = table_q15_mve<false>(vqaddq_s16(vld1q_s16(gx + 2 * H + j), vld1q_s16(gh + 2 * H + j)));
      const int16x8_t og = table_q15_mve<true>(vqaddq_s16(vld1q_s16(gx + 3 * H + j), vld1q_s16(gh + 3 * H + j)));
      const int16x8_t c = vld1q_s16(s.c + j);
      // f c + (i g >> k) (its 2^14 and the shift by 15: VQRSHRNB / VQRSHRNT, the rounding shift
      // and sat16 of each lane, exact as the sum with 2^14 stays inside int32), then o tanh(c')
      // by VRSHRNB / VRSHRNT (it fits int16).
      const int32x4_t sum_b = vaddq_s32(vmullbq_int_s16(fg, c), vshrq_n_s32(vmullbq_int_s16(ig, gg), 15 - CellFrac));
      const int32x4_t sum_t = vaddq_s32(vmulltq_int_s16(fg, c), vshrq_n_s32(vmulltq_int_s16(ig, gg), 15 - CellFrac));
      const int16x8_t c_new = vqrshrntq_n_s32(vqrshrnbq_n_s32(vdupq_n_s16(0), sum_b, 15), sum_t, 15);
      vst1q_s16(s.c + j, c_new);
      int16x8_t ct = c_new;
      if constexpr (CellFrac < 12) ct = vqshlq_n_s16(c_new, 12 - CellFrac);
      const int16x8_t t = table_q15_mve<false>(ct);
      vst1q_s16(s.h + j, vrshrntq_n_s32(vrshrnbq_n_s32(vdupq_n_s16(0), vmullbq_int_s16(og, t), 15),
                                        vmulltq_int_s16(og, t), 15));
    }
  }
#endif

  /// One time step: reads x (In values, 4-byte aligned) and state, updates state in place.
  static void step(const Params& p, const q15_t* x, State& s, Gates* gates = nullptr) noexcept {
    alignas(8) q15_t gx[Base::kGates];
    alignas(8) q15_t gh[Base::kGates];
    Base::project(p, x, s.h, gx, gh);
#if QUADFX_ACTIVATIONS_MVE
    if constexpr (kMveCell) {
      if (gates == nullptr) {
        cell_mve(gx, gh, s);
        return;
      }
    }
#endif
#if QUADFX_ACTIVATIONS_DSP
    if constexpr (std::is_same_v<Maths, TableMaths> && Hidden % 2 == 0) {
      // Two units per pass: each gate's two pre-activations by one QADD16 of two words, the
      // tables by table_q15_dsp; the same integers as the loop below.
      const auto pre = [&](int k, int j) noexcept {
        return __qadd16(static_cast<int16x2_t>(detail::load_word(gx + k * Hidden + j)),
                        static_cast<int16x2_t>(detail::load_word(gh + k * Hidden + j)));
      };
      for (int j = 0; j < Hidden; j += 2) {
        const std::int32_t pi = static_cast<std::int32_t>(pre(0, j)), pf = static_cast<std::int32_t>(pre(1, j));
        const std::int32_t pg = static_cast<std::int32_t>(pre(2, j)), po = static_cast<std::int32_t>(pre(3, j));
        for (int u = 0; u < 2; ++u) {
          const int sh = 16 * u;
          const auto half = [sh](std::int32_t w) noexcept { return static_cast<std::int32_t>(static_cast<std::int16_t>(w >> sh)); };
          const std::int32_t ig = table_q15_dsp<true, GateFrac>(half(pi));
          const std::int32_t fg = table_q15_dsp<true, GateFrac>(half(pf));
          const std::int32_t gg = table_q15_dsp<false, GateFrac>(half(pg));
          const std::int32_t og = table_q15_dsp<true, GateFrac>(half(po));
          unit_update(j + u, ig, fg, gg, og, s, gates);
        }
      }
      return;
    }
#endif
    for (int j = 0; j < Hidden; ++j) {
      const std::int32_t ig = Maths::template sigmoid_from<GateFrac>(add_sat16(gx[j], gh[j]));
      const std::int32_t fg = Maths::template sigmoid_from<GateFrac>(add_sat16(gx[Hidden + j], gh[Hidden + j]));
      const std::int32_t gg = Maths::template tanh_from<GateFrac>(add_sat16(gx[2 * Hidden + j], gh[2 * Hidden + j]));
      const std::int32_t og = Maths::template sigmoid_from<GateFrac>(add_sat16(gx[3 * Hidden + j], gh[3 * Hidden + j]));
      unit_update(j, ig, fg, gg, og, s, gates);
    }
  }

 private:
  /// Unit j's c' and h' from its activated gates (Q0.15), and the gates reported if asked.
  static void unit_update(int j, std::int32_t ig, std::int32_t fg, std::int32_t gg, std::int32_t og, State& s,
                          Gates* gates) noexcept {
    const q15_t c_new = cell_update(fg, s.c[j], ig * gg);
    std::int32_t t;
#if QUADFX_ACTIVATIONS_DSP
    if constexpr (std::is_same_v<Maths, TableMaths>) {  // cell_tanh by the pair table
      if constexpr (CellFrac >= 12) t = table_q15_dsp<false, CellFrac>(c_new);
      else t = table_q15_dsp<false, 12>(shl_sat16(c_new, 12 - CellFrac));
    } else {
      t = cell_tanh(c_new);
    }
#else
    t = cell_tanh(c_new);
#endif
    s.c[j] = c_new;
    s.h[j] = static_cast<q15_t>(rounding_rshift(og * t, 15));
    if (gates != nullptr) {
      gates->i[j] = static_cast<q15_t>(ig);
      gates->f[j] = static_cast<q15_t>(fg);
      gates->g[j] = static_cast<q15_t>(gg);
      gates->o[j] = static_cast<q15_t>(og);
    }
  }
};

}  // namespace quadfx::kern
