// Runs the golden cases of golden_vectors.hpp against the kernels; shared by the host tests
// (GoogleTest) and the QEMU target tests (on-board harness). Each function returns the number
// of mismatching integers (0 = bit-exact) and, on the target, also compares the DSP path with
// the portable path. No heap: packed weights live in static buffers per case.
#pragma once

#include <cstdint>

#include "golden_vectors.hpp"
#include "quadfx/kernels/activations.hpp"
#include "quadfx/kernels/dense.hpp"
#include "quadfx/kernels/lstm.hpp"
#include "quadfx/kernels/qformat.hpp"

namespace quadfx_golden {

inline int check_requant() noexcept {
  int bad = 0;
  for (int i = 0; i < requant::kCount; ++i) {
    const quadfx::kern::Requant r{requant::multiplier[i], requant::shift[i]};
    bad += quadfx::kern::requantize(requant::acc[i], r) != requant::out[i];
  }
  return bad;
}

inline int check_activations() noexcept {
  using namespace quadfx::kern;
  int bad = 0;
  for (int i = 0; i < act::kCount; ++i) {
    const q15_t x = act::x[i];
    bad += tanh_q15(x) != act::tanh_q15[i];
    bad += sigmoid_q15(x) != act::sigmoid_q15[i];
    bad += elu_q<12>(x) != act::elu_q12[i];
    bad += elu_q<10>(x) != act::elu_q10[i];
    bad += elu_q<15>(x) != act::elu_q15[i];
    bad += elu_q<4>(x) != act::elu_q4[i];
    bad += elu_q<0>(x) != act::elu_q0[i];
    bad += relu_q(x) != act::relu[i];
  }
  // the in-place array form gives the same integers
  alignas(4) static q15_t buf[act::kCount];
  for (int i = 0; i < act::kCount; ++i) buf[i] = act::x[i];
  activate<Act::Elu, 12>(buf, act::kCount);
  for (int i = 0; i < act::kCount; ++i) bad += buf[i] != act::elu_q12[i];
  return bad;
}

/// Dense case `C` (a namespace of golden_vectors.hpp wrapped in a struct by the macro below).
template <typename WeightT, int In, int Out, int NVec>
int check_dense(const WeightT* w, const std::int64_t* bias, const quadfx::kern::Requant* rq,
                const std::int16_t* x, const std::int16_t* y) noexcept {
  using D = quadfx::kern::Dense<In, Out, WeightT>;
  alignas(8) static WeightT packed[D::kPackedWeights];
  alignas(8) static quadfx::kern::q15_t in[In];
  alignas(8) static quadfx::kern::q15_t out[Out];
  alignas(8) static quadfx::kern::q15_t out_portable[Out];
  D::pack_weights(w, packed);
  int bad = 0;
  for (int o = 0; o < Out; ++o)
    for (int i = 0; i < In; ++i) bad += D::packed_at(packed, o, i) != w[o * In + i];
  const typename D::Params p{packed, bias, rq};
  for (int k = 0; k < NVec; ++k) {
    for (int i = 0; i < In; ++i) in[i] = x[k * In + i];
    D::forward(p, in, out);
    D::forward_portable(p, in, out_portable);
    for (int o = 0; o < Out; ++o) {
      bad += out[o] != y[k * Out + o];
      bad += out_portable[o] != y[k * Out + o];
    }
  }
  return bad;
}

#define QUADFX_GOLDEN_DENSE(ns, WeightT) \
  (::quadfx_golden::check_dense<WeightT, ns::kIn, ns::kOut, ns::kVectors>(ns::w, ns::bias, ns::requant, ns::x, ns::y))

template <typename WeightT, int In, int Hidden, int Steps>
int check_lstm(const WeightT* w_ih, const WeightT* w_hh, const std::int64_t* bias,
               const quadfx::kern::Requant* rq_ih, const quadfx::kern::Requant* rq_hh,
               const std::int16_t* x, const std::int16_t* h, const std::int16_t* c,
               const std::int16_t* gates) noexcept {
  using L = quadfx::kern::Lstm<In, Hidden, WeightT>;
  alignas(8) static WeightT pih[L::InputDense::kPackedWeights];
  alignas(8) static WeightT phh[L::RecurrentDense::kPackedWeights];
  alignas(8) static quadfx::kern::q15_t in[In];
  static typename L::State state;
  static typename L::Gates g;
  L::InputDense::pack_weights(w_ih, pih);
  L::RecurrentDense::pack_weights(w_hh, phh);
  const typename L::Params p{{pih, bias, rq_ih}, {phh, nullptr, rq_hh}};
  int bad = 0;
  // Run the sequence twice: reset() must give the same integers again. The first pass reports
  // the gates (the scalar cell), the second does not (the vector cell where there is one).
  for (int pass = 0; pass < 2; ++pass) {
    state.reset();
    for (int t = 0; t < Steps; ++t) {
      for (int i = 0; i < In; ++i) in[i] = x[t * In + i];
      L::step(p, in, state, pass == 0 ? &g : nullptr);
      for (int j = 0; j < Hidden; ++j) {
        bad += state.h[j] != h[t * Hidden + j];
        bad += state.c[j] != c[t * Hidden + j];
        if (pass != 0) continue;
        const int base = t * 4 * Hidden;
        bad += g.i[j] != gates[base + j];
        bad += g.f[j] != gates[base + Hidden + j];
        bad += g.g[j] != gates[base + 2 * Hidden + j];
        bad += g.o[j] != gates[base + 3 * Hidden + j];
      }
    }
  }
  return bad;
}

#define QUADFX_GOLDEN_LSTM(ns, WeightT)                                                              \
  (::quadfx_golden::check_lstm<WeightT, ns::kIn, ns::kHidden, ns::kSteps>(                           \
      ns::w_ih, ns::w_hh, ns::bias, ns::requant_ih, ns::requant_hh, ns::x, ns::h, ns::c, ns::gates))

}  // namespace quadfx_golden
