// A generated recurrent model against its golden vectors (<name>.golden.hpp): host test
// (test_generated.cpp) and board test (target_generated.cpp) run this same code. No heap, no
// exceptions, no I/O: it counts what differs and the callers assert on the counts.
//   - quantize_input(kRawInput[k]) == kInputQ[k] for every step,
//   - forward over the consecutive steps from reset() == kOutputQ[k] (the state carried along),
//   - step 0 again without reset() differs from kOutputQ[0] (the state persisted),
//   - after reset() step 0 equals kOutputQ[0] again.
#pragma once

#include <cstdint>

#include "quadfx/kernels/qformat.hpp"

namespace quadfx::codegen_test {

struct GoldenResult {
  int steps = 0;
  int input_mismatches = 0;   // integer inputs that differ from kInputQ
  int output_mismatches = 0;  // integer outputs that differ from kOutputQ
  int first_bad_step = -1;    // first step with any mismatch (-1: none)
  bool state_persists = false;  // step 0 repeated without reset() gave a different output
  bool reset_restores = false;  // step 0 after reset() gave kOutputQ[0] exactly
};

template <typename M, int Steps, int In, int Out>
GoldenResult run_golden_sequence(const float (&raw)[Steps][In], const std::int16_t (&in_q)[Steps][In],
                                 const std::int16_t (&out_q)[Steps][Out], typename M::State& state) noexcept {
  static_assert(In == M::kInputSize && Out == M::kOutputSize, "golden vectors of another model");
  GoldenResult r;
  r.steps = Steps;
  alignas(8) kern::q15_t x[M::kInputSize];
  kern::q15_t y[M::kOutputSize];
  state.reset();
  for (int k = 0; k < Steps; ++k) {
    M::quantize_input(raw[k], x);
    const int bad_before = r.input_mismatches + r.output_mismatches;
    for (int i = 0; i < In; ++i) r.input_mismatches += x[i] != in_q[k][i];
    M::forward(x, state, y);
    for (int o = 0; o < Out; ++o) r.output_mismatches += y[o] != out_q[k][o];
    if (r.first_bad_step < 0 && r.input_mismatches + r.output_mismatches != bad_before) r.first_bad_step = k;
  }
  M::quantize_input(raw[0], x);
  M::forward(x, state, y);  // no reset: the state of step Steps - 1 is still there
  for (int o = 0; o < Out; ++o) r.state_persists = r.state_persists || y[o] != out_q[0][o];
  state.reset();
  M::forward(x, state, y);
  r.reset_restores = true;
  for (int o = 0; o < Out; ++o) r.reset_restores = r.reset_restores && y[o] == out_q[0][o];
  return r;
}

}  // namespace quadfx::codegen_test
