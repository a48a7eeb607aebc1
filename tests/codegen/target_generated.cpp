// On the board (QEMU): the committed generated models reproduce, bit for bit, the golden
// integers quadfx-codegen computed on the host (weights/generated/quadfx/weights/<name>.golden.hpp and the test
// models' tests/codegen/models/generated: GRU int16, GRU int8 + head, 2-layer LSTM), the
// recurrent state persists until reset(), the decision table is exact on its grid; and the
// instructions per inference are printed (figures only: -icount, see tests/target/bench_target.cpp).
#include <cstdint>

#include "quadfx/weights/decision_table.hpp"
#include "quadfx/weights/example_estimator.golden.hpp"
#include "quadfx/weights/example_estimator.hpp"
#include "quadfx/weights/example_gru.golden.hpp"
#include "quadfx/weights/example_gru.hpp"
#include "quadfx/weights/example_gru_i8.golden.hpp"
#include "quadfx/weights/example_gru_i8.hpp"
#include "quadfx/weights/example_lstm2.golden.hpp"
#include "quadfx/weights/example_lstm2.hpp"
#include "quadfx/weights/example_policy.golden.hpp"
#include "quadfx/weights/example_policy.hpp"
#include "golden_sequence.hpp"
#include "harness.hpp"
#include "quadfx/hal/board.hpp"

#ifndef QUADFX_ICOUNT_SHIFT
#define QUADFX_ICOUNT_SHIFT 0
#endif

namespace {

namespace pol = quadfx::weights::example_policy;
namespace est = quadfx::weights::example_estimator;
namespace dt = quadfx::weights::decision_table;
using quadfx::kern::q15_t;

template <typename F>
double instructions(F&& f) noexcept {
  const std::uint32_t t0 = quadfx::hal::counter_now();
  f();
  const std::uint32_t t1 = quadfx::hal::counter_now();
  return static_cast<double>(quadfx::hal::counter_elapsed(t0, t1)) * quadfx::hal::kCounterNsPerTickExact /
         static_cast<double>(1u << QUADFX_ICOUNT_SHIFT);
}

}  // namespace

QFX_TEST(example_policy_golden_integers) {
  using M = pol::Model;
  static_assert(!pol::golden::kSequential, "an MLP's golden rows are independent");
  for (int k = 0; k < pol::golden::kSteps; ++k) {
    alignas(8) q15_t x[M::kInputSize];
    M::quantize_input(pol::golden::kRawInput[k], x);
    for (int i = 0; i < M::kInputSize; ++i) QFX_CHECK_EQ(x[i], pol::golden::kInputQ[k][i]);
    q15_t y[M::kOutputSize];
    M::forward(x, y);
    for (int o = 0; o < M::kOutputSize; ++o) QFX_CHECK_EQ(y[o], pol::golden::kOutputQ[k][o]);
  }
  alignas(8) q15_t x[M::kInputSize];
  q15_t y[M::kOutputSize];
  M::quantize_input(pol::golden::kRawInput[0], x);
  const double n = instructions([&] { M::forward(x, y); });
  quadfx::hal::log_printf("  example_policy forward: %.0f instructions, %u MACs, %.2f instructions/MAC\n", n,
                          static_cast<unsigned>(M::kMacs), n / static_cast<double>(M::kMacs));
}

QFX_TEST(example_estimator_golden_sequence_and_state) {
  using M = est::Model;
  static_assert(est::golden::kSequential, "LSTM golden steps are consecutive from reset");
  static M::State state;
  state.reset();
  q15_t first = 0;
  for (int k = 0; k < est::golden::kSteps; ++k) {
    alignas(8) q15_t x[M::kInputSize];
    M::quantize_input(est::golden::kRawInput[k], x);
    for (int i = 0; i < M::kInputSize; ++i) QFX_CHECK_EQ(x[i], est::golden::kInputQ[k][i]);
    q15_t y[M::kOutputSize];
    M::forward(x, state, y);
    QFX_CHECK_EQ(y[0], est::golden::kOutputQ[k][0]);
    if (k == 0) first = y[0];
  }
  state.reset();
  alignas(8) q15_t x[M::kInputSize];
  q15_t y[M::kOutputSize];
  M::quantize_input(est::golden::kRawInput[0], x);
  const double n = instructions([&] { M::forward(x, state, y); });
  QFX_CHECK_EQ(y[0], first);  // reset() restores the step-0 result
  quadfx::hal::log_printf("  example_estimator step: %.0f instructions, %u MACs, %.2f instructions/MAC\n", n,
                          static_cast<unsigned>(M::kMacs), n / static_cast<double>(M::kMacs));
}

namespace {

// Golden sequence + state checks (golden_sequence.hpp, as the host test runs them), then the
// instructions of one step from reset.
template <typename M, int Steps, int In, int Out>
void check_recurrent_model(const char* name, const float (&raw)[Steps][In], const std::int16_t (&in_q)[Steps][In],
                           const std::int16_t (&out_q)[Steps][Out]) noexcept {
  static typename M::State state;
  const auto r = quadfx::codegen_test::run_golden_sequence<M>(raw, in_q, out_q, state);
  QFX_CHECK_EQ(r.input_mismatches, 0);
  QFX_CHECK_EQ(r.output_mismatches, 0);
  QFX_CHECK_EQ(r.first_bad_step, -1);
  QFX_CHECK(r.state_persists);
  QFX_CHECK(r.reset_restores);
  alignas(8) q15_t x[M::kInputSize];
  q15_t y[M::kOutputSize];
  M::quantize_input(raw[0], x);
  state.reset();
  const double n = instructions([&] { M::forward(x, state, y); });
  quadfx::hal::log_printf("  %s step: %d golden steps bit-exact, %.0f instructions, %u MACs, %.2f instructions/MAC\n", name,
                          r.output_mismatches == 0 && r.input_mismatches == 0 ? Steps : 0, n, static_cast<unsigned>(M::kMacs),
                          n / static_cast<double>(M::kMacs));
}

}  // namespace

QFX_TEST(example_gru_golden_sequence_and_state) {
  namespace g = quadfx::weights::example_gru::golden;
  check_recurrent_model<quadfx::weights::example_gru::Model>("example_gru (GRU 45->64, int16)", g::kRawInput, g::kInputQ, g::kOutputQ);
}

QFX_TEST(example_gru_i8_golden_sequence_and_state) {
  namespace g = quadfx::weights::example_gru_i8::golden;
  check_recurrent_model<quadfx::weights::example_gru_i8::Model>("example_gru_i8 (GRU 45->64 int8 + dense 64->1)", g::kRawInput,
                                                                g::kInputQ, g::kOutputQ);
}

QFX_TEST(example_lstm2_golden_sequence_and_state) {
  namespace g = quadfx::weights::example_lstm2::golden;
  check_recurrent_model<quadfx::weights::example_lstm2::Model>("example_lstm2 (LSTM 45->64->64, int16)", g::kRawInput, g::kInputQ,
                                                               g::kOutputQ);
}

QFX_TEST(decision_table_exact_on_grid) {
  for (int i = 0; i < dt::kNumFriction; ++i)
    for (int j = 0; j < dt::kNumSpeed; ++j)
      QFX_CHECK(dt::com_height_offset_m(dt::kFrictionAxis[i], dt::kSpeedAxisMps[j]) == dt::kComHeightOffsetM[i][j]);
}

int main() { return qfx_test::run_all("generated"); }
