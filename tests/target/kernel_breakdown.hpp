// Per-layer, per-stage instruction breakdown of the kernels under QEMU -icount (icount.hpp),
// shared by quadfx-bench-target and quadfx-profile. Prints figures; never fails on one.
//
// A layer of the given type (the generated model's own Dense / Lstm types in the profile) is
// filled with seeded data at trained-network scale (weights and inputs a quarter of the int16
// range, requant factors that put the outputs near +-2^12, so most accumulators fit 32 bits
// and a few saturate, as in the shipped networks), and its stages are timed apart:
//   dense  forward (the whole Dense::forward), requant (Dense::requantize_rows, forward's own
//          requantisation, on each row's exact accumulator), act (the activation over the outputs), floor (MACs / 2: one
//          SMLALD/SMLAD per two MACs, the multiply count a DSP-extension M4 cannot go below),
//          mac+rows = forward - requant: the MAC loop with its loads and the per-row set-up
//          (the DSP int16 path requantises inside its asm: requant is the same work timed
//          apart, in C), forward_act (the layer with its activation, as generated code calls it).
//   lstm   step (Lstm::step), proj (the two gate projections, Dense forward each, requant
//          included), gates (the 4H sigmoid/tanh of the gate pre-activations), cell (the cell
//          and hidden update: step - proj - gates), floor (MACs / 2).
// Each region runs kReps times between two counter reads; the empty region is subtracted.
#pragma once

#include <cmath>
#include <cstdint>

#include "icount.hpp"
#include "quadfx/hal/board.hpp"
#include "quadfx/kernels/activations.hpp"
#include "quadfx/kernels/dense.hpp"
#include "quadfx/kernels/lstm.hpp"

namespace qfx_breakdown {

namespace kern = ::quadfx::kern;

inline qfx_icount::Calibration& calibration() noexcept {
  static qfx_icount::Calibration c;
  return c;
}

inline std::uint32_t& lcg_state() noexcept {
  static std::uint32_t s = 0x2545F491u;
  return s;
}
inline std::uint32_t next_u32() noexcept {
  std::uint32_t& s = lcg_state();
  s = s * 1664525u + 1013904223u;
  return s;
}
/// Uniform in [-2^(bits-1), 2^(bits-1)).
inline std::int32_t next_signed(int bits) noexcept {
  return static_cast<std::int32_t>(next_u32() >> (32 - bits)) - (std::int32_t{1} << (bits - 1));
}

constexpr int kReps = 8;

/// Instructions per call of f (mean of kReps calls, empty region subtracted).
template <typename F>
double instructions_per_call(F&& f) noexcept {
  using quadfx::hal::counter_elapsed;
  using quadfx::hal::counter_now;
  f();
  std::uint32_t t0 = counter_now();
  for (int r = 0; r < kReps; ++r) __asm__ volatile("" ::: "memory");
  std::uint32_t t1 = counter_now();
  const std::uint32_t empty = counter_elapsed(t0, t1);
  t0 = counter_now();
  for (int r = 0; r < kReps; ++r) {
    f();
    __asm__ volatile("" ::: "memory");
  }
  t1 = counter_now();
  const std::uint32_t ticks = counter_elapsed(t0, t1) - empty;
  return qfx_icount::instructions(calibration(), static_cast<double>(ticks)) / kReps;
}

/// Requant factor that maps a sum of n products of two values of 2^(bits-1) magnitude
/// (random signs) to about 2^12.
inline kern::Requant requant_for(int n, int weight_bits, int input_bits) noexcept {
  const double rms = std::sqrt(static_cast<double>(n)) * std::ldexp(1.0, weight_bits - 2) * std::ldexp(1.0, input_bits - 2);
  return kern::make_requant(4096.0 / rms);
}

template <typename D>
struct DenseData {
  using W = typename D::Weight;
  static constexpr int kWBits = sizeof(W) == 1 ? 7 : 14;  // a quarter of the range
  alignas(8) W row_major[D::kIn * D::kOut];
  alignas(8) W packed[D::kPackedWeights];
  typename D::Bias bias[D::kOut];
  kern::Requant rq[D::kOut];
  std::int64_t acc[D::kOut];
  alignas(8) kern::q15_t x[D::kIn];
  alignas(8) kern::q15_t y[D::kOut];
  alignas(8) kern::q15_t y_copy[D::kOut];

  void init() noexcept {
    for (auto& w : row_major) w = static_cast<W>(next_signed(kWBits));
    D::pack_weights(row_major, packed);
    for (auto& v : x) v = static_cast<kern::q15_t>(next_signed(14));
    const kern::Requant r = requant_for(D::kIn, kWBits, 14);
    for (int o = 0; o < D::kOut; ++o) {
      rq[o] = r;
      bias[o] = next_signed(20);
      std::int64_t a = bias[o];
      for (int i = 0; i < D::kIn; ++i) a += static_cast<std::int32_t>(row_major[o * D::kIn + i]) * x[i];
      acc[o] = a;
    }
  }
  typename D::Params params() const noexcept { return {packed, bias, rq}; }
};

struct DenseFigures {
  double forward, requant, act, fused;  // fused: forward_act (the layer and its activation, as generated code calls it)
};

/// Times one dense layer with activation A (output format FracBits) and prints one row.
template <typename D, kern::Act A, int FracBits>
DenseFigures dense_breakdown(const char* name) noexcept {
  static DenseData<D> d;
  d.init();
  const auto p = d.params();
  DenseFigures f{};
  f.forward = instructions_per_call([&] { D::forward(p, d.x, d.y); });
  f.fused = A == kern::Act::None ? f.forward
                                 : instructions_per_call([&] { D::template forward_act<A, FracBits>(p, d.x, d.y_copy); });
  f.requant = instructions_per_call([&] { D::requantize_rows(p, 0, D::kOut, d.acc, d.y); });
  const double copy = instructions_per_call([&] {
    for (int o = 0; o < D::kOut; ++o) d.y_copy[o] = d.y[o];
  });
  f.act = A == kern::Act::None ? 0.0
                               : instructions_per_call([&] {
                                   for (int o = 0; o < D::kOut; ++o) d.y_copy[o] = d.y[o];
                                   kern::activate<A, FracBits>(d.y_copy, D::kOut);
                                 }) - copy;
  const double macs = static_cast<double>(D::kMacs);
  quadfx::hal::log_printf(
      "  %-18s %4dx%-4d %6.0f MACs: forward %7.0f (%.3f/MAC) = mac+rows %7.0f + requant %6.0f (%.1f/row); "
      "act %6.0f (%.1f/value); forward_act %7.0f (%.3f/MAC); floor %6.0f (0.500/MAC)\n",
      name, D::kIn, D::kOut, macs, f.forward, f.forward / macs, f.forward - f.requant, f.requant,
      f.requant / D::kOut, f.act, f.act / D::kOut, f.fused, f.fused / macs, macs / 2.0);
  return f;
}

template <typename L>
struct LstmData {
  using W = typename L::InputDense::Weight;
  static constexpr int kWBits = sizeof(W) == 1 ? 7 : 14;
  alignas(8) W wih[L::InputDense::kPackedWeights];
  alignas(8) W whh[L::RecurrentDense::kPackedWeights];
  std::int64_t bias[L::kGates];  // Dense::Bias of the gate projections
  kern::Requant rq_ih[L::kGates], rq_hh[L::kGates];
  alignas(8) kern::q15_t x[L::kIn];
  alignas(8) kern::q15_t gx[L::kGates];
  alignas(8) kern::q15_t gh[L::kGates];
  kern::q15_t out[L::kGates];
  typename L::State state;
  typename L::State state0;

  void init() noexcept {
    for (auto& w : wih) w = static_cast<W>(next_signed(kWBits));
    for (auto& w : whh) w = static_cast<W>(next_signed(kWBits));
    for (auto& v : x) v = static_cast<kern::q15_t>(next_signed(14));
    // gate pre-activations near +-2 (Q3.12 8192): the gates' tables are read across their range
    const kern::Requant rx = requant_for(L::kIn, kWBits, 14);
    const kern::Requant rh = requant_for(L::kHidden, kWBits, 14);
    for (int k = 0; k < L::kGates; ++k) {
      bias[k] = next_signed(20);
      rq_ih[k] = rx;
      rq_hh[k] = rh;
    }
    state.reset();
    for (int j = 0; j < L::kHidden; ++j) {
      state.h[j] = static_cast<kern::q15_t>(next_signed(14));
      state.c[j] = static_cast<kern::q15_t>(next_signed(13));
    }
    state0 = state;
  }
  typename L::Params params() const noexcept { return {{wih, bias, rq_ih}, {whh, nullptr, rq_hh}}; }
};

/// Times one LSTM step and its stages and prints one row.
template <typename L>
double lstm_breakdown(const char* name) noexcept {
  static LstmData<L> d;
  d.init();
  const auto p = d.params();
  constexpr int H = L::kHidden;
  constexpr int G = L::kGateFrac;
  const double step = instructions_per_call([&] {
    d.state = d.state0;
    L::step(p, d.x, d.state);
  });
  const double reset = instructions_per_call([&] { d.state = d.state0; });
  const double proj = instructions_per_call([&] { L::Base::project(p, d.x, d.state0.h, d.gx, d.gh); });
  const double gates = instructions_per_call([&] {
#if QUADFX_ACTIVATIONS_DSP
    // the DSP step's gates: two pre-activations per QADD16, the pair tables
    for (int j = 0; j < H; j += 2) {
      for (int k = 0; k < 4; ++k) {
        const std::int32_t pre = __qadd16(static_cast<int16x2_t>(kern::detail::load_word(d.gx + k * H + j)),
                                          static_cast<int16x2_t>(kern::detail::load_word(d.gh + k * H + j)));
        for (int u = 0; u < 2; ++u) {
          const std::int32_t v = static_cast<std::int16_t>(pre >> (16 * u));
          d.out[k * H + j + u] = static_cast<kern::q15_t>(k == 2 ? kern::table_q15_dsp<false, G>(v) : kern::table_q15_dsp<true, G>(v));
        }
      }
    }
#else
    for (int j = 0; j < H; ++j) {
      d.out[j] = kern::sigmoid_q15_from<G>(kern::add_sat16(d.gx[j], d.gh[j]));
      d.out[H + j] = kern::sigmoid_q15_from<G>(kern::add_sat16(d.gx[H + j], d.gh[H + j]));
      d.out[2 * H + j] = kern::tanh_q15_from<G>(kern::add_sat16(d.gx[2 * H + j], d.gh[2 * H + j]));
      d.out[3 * H + j] = kern::sigmoid_q15_from<G>(kern::add_sat16(d.gx[3 * H + j], d.gh[3 * H + j]));
    }
#endif
  });
  const double s = step - reset;
  const double macs = static_cast<double>(L::kMacs);
  bool vector_cell = false;
#if QUADFX_ACTIVATIONS_MVE
  vector_cell = L::kMveCell;
#endif
  if (vector_cell) {
    // The MVE cell does gates and cell update together: step - proj is both.
    quadfx::hal::log_printf(
        "  %-18s %4d->%-3d %6.0f MACs: step %7.0f (%.3f/MAC) = proj %7.0f (%.3f/MAC, %d requant rows) + gates and "
        "cell (MVE, 8 units per pass) %6.0f (%.1f/unit; scalar gates alone %.0f); floor %6.0f (0.500/MAC)\n",
        name, L::kIn, H, macs, s, s / macs, proj, proj / macs, 2 * L::kGates, s - proj, (s - proj) / H, gates,
        macs / 2.0);
    return s;
  }
  quadfx::hal::log_printf(
      "  %-18s %4d->%-3d %6.0f MACs: step %7.0f (%.3f/MAC) = proj %7.0f (%.3f/MAC, %d requant rows) + gates %6.0f "
      "(%.1f/unit) + cell %6.0f (%.1f/unit); floor %6.0f (0.500/MAC)\n",
      name, L::kIn, H, macs, s, s / macs, proj, proj / macs, 2 * L::kGates, gates, gates / H, s - proj - gates,
      (s - proj - gates) / H, macs / 2.0);
  return s;
}

}  // namespace qfx_breakdown
