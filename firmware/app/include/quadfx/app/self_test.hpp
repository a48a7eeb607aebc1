// Boot self-test: the deployed networks reproduce their committed golden vectors (quadfx-
// codegen's <model>.golden.hpp: the first steps of a calibration sequence, the quantised input
// and the integer output as the code generator's own runner computed them) bit for bit.
// quadfx-fw runs it before its first period and refuses to enter Run on a mismatch
// (ControlLoop::refuse_run), counted in the SelfTestFailures status counter and printed in the
// board log. board_self_test() (board_controller.hpp) runs it for the board's networks.
#pragma once

#include <cstdint>

namespace quadfx::app {

struct SelfTestResult {
  std::uint32_t policy_steps = 0, policy_mismatches = 0;
  std::uint32_t estimator_steps = 0, estimator_mismatches = 0;
  std::uint32_t failures() const noexcept { return policy_mismatches + estimator_mismatches; }
};

namespace detail {
template <int N>
bool same(const std::int16_t* a, const std::int16_t (&b)[N]) noexcept {
  bool ok = true;
  for (int i = 0; i < N; ++i) ok &= a[i] == b[i];
  return ok;
}
}  // namespace detail

/// Golden steps of a stateless model (Model::forward(in, out)) that differ.
template <class Model, int Steps, int In, int Out>
std::uint32_t golden_mismatches(const float (&raw)[Steps][In], const std::int16_t (&in_q)[Steps][In],
                                const std::int16_t (&out_q)[Steps][Out]) noexcept {
  static_assert(In == Model::kInputSize && Out == Model::kOutputSize, "golden vectors of another model");
  std::uint32_t bad = 0;
  alignas(4) std::int16_t in[In];
  alignas(4) std::int16_t out[Out];
  for (int s = 0; s < Steps; ++s) {
    Model::quantize_input(raw[s], in);
    Model::forward(in, out);
    if (!detail::same(in, in_q[s]) || !detail::same(out, out_q[s])) ++bad;
  }
  return bad;
}

/// Golden steps of a recurrent model (Model::forward(in, state, out)), from a fresh state.
template <class Model, int Steps, int In, int Out>
std::uint32_t golden_mismatches_recurrent(const float (&raw)[Steps][In], const std::int16_t (&in_q)[Steps][In],
                                          const std::int16_t (&out_q)[Steps][Out]) noexcept {
  static_assert(In == Model::kInputSize && Out == Model::kOutputSize, "golden vectors of another model");
  std::uint32_t bad = 0;
  alignas(4) std::int16_t in[In];
  alignas(4) std::int16_t out[Out];
  typename Model::State state{};
  state.reset();
  for (int s = 0; s < Steps; ++s) {
    Model::quantize_input(raw[s], in);
    Model::forward(in, state, out);
    if (!detail::same(in, in_q[s]) || !detail::same(out, out_q[s])) ++bad;
  }
  return bad;
}

}  // namespace quadfx::app
