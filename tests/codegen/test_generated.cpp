// The committed generated models (weights/generated) against the golden vectors codegen put in
// their reports: the compiled C++ must reproduce codegen's integer runner bit for bit, the
// float wrapper must quantise inputs identically, and LSTM state must persist until reset().
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "quadfx/weights/example_estimator.hpp"
#include "quadfx/weights/example_gru.golden.hpp"
#include "quadfx/weights/example_gru.hpp"
#include "quadfx/weights/example_gru_i8.golden.hpp"
#include "quadfx/weights/example_gru_i8.hpp"
#include "quadfx/weights/example_lstm2.golden.hpp"
#include "quadfx/weights/example_lstm2.hpp"
#include "quadfx/weights/example_policy.hpp"
#include "golden_sequence.hpp"

namespace {

nlohmann::json load_report(const std::string& name) {
  std::ifstream in(std::string(QUADFX_WEIGHTS_DIR) + "/generated/" + name + ".report.json");
  EXPECT_TRUE(in.good()) << name;
  return nlohmann::json::parse(in);
}

}  // namespace

TEST(GeneratedModels, PolicyReproducesGoldenIntegers) {
  using M = quadfx::weights::example_policy::Model;
  const auto r = load_report("example_policy");
  const auto& g = r["golden"];
  ASSERT_GE(g["raw_input"].size(), 4u);
  EXPECT_EQ(r["input_frac_bits"].get<int>(), M::InputQ::kFracBits);
  EXPECT_EQ(r["output_frac_bits"].get<int>(), M::OutputQ::kFracBits);
  EXPECT_EQ(r["macs"].get<std::size_t>(), M::kMacs);
  for (std::size_t k = 0; k < g["raw_input"].size(); ++k) {
    const auto raw = g["raw_input"][k].get<std::vector<float>>();
    const auto in_q = g["input_q"][k].get<std::vector<std::int16_t>>();
    const auto out_q = g["output_q"][k].get<std::vector<std::int16_t>>();
    ASSERT_EQ(raw.size(), static_cast<std::size_t>(M::kInputSize));
    alignas(8) quadfx::kern::q15_t x[M::kInputSize];
    M::quantize_input(raw.data(), x);
    for (int i = 0; i < M::kInputSize; ++i) ASSERT_EQ(x[i], in_q[i]) << "step " << k << " input " << i;
    quadfx::kern::q15_t y[M::kOutputSize];
    M::forward(x, y);
    for (int o = 0; o < M::kOutputSize; ++o) ASSERT_EQ(y[o], out_q[o]) << "step " << k << " output " << o;
    float yf[M::kOutputSize];
    M::forward_float(raw.data(), yf);
    for (int o = 0; o < M::kOutputSize; ++o) EXPECT_FLOAT_EQ(yf[o], M::OutputQ::to_float(out_q[o])) << "scale 1, offset 0";
  }
}

TEST(GeneratedModels, EstimatorReproducesGoldenSequenceAndKeepsState) {
  using M = quadfx::weights::example_estimator::Model;
  const auto r = load_report("example_estimator");
  const auto& g = r["golden"];
  ASSERT_GE(g["raw_input"].size(), 4u);
  M::State st;
  st.reset();
  std::vector<quadfx::kern::q15_t> first_out;
  for (std::size_t k = 0; k < g["raw_input"].size(); ++k) {
    const auto raw = g["raw_input"][k].get<std::vector<float>>();
    const auto out_q = g["output_q"][k].get<std::vector<std::int16_t>>();
    alignas(8) quadfx::kern::q15_t x[M::kInputSize];
    M::quantize_input(raw.data(), x);
    quadfx::kern::q15_t y[M::kOutputSize];
    M::forward(x, st, y);
    ASSERT_EQ(y[0], out_q[0]) << "step " << k << " (state carried from the previous steps)";
    if (k == 0) first_out.push_back(y[0]);
  }
  // Feeding step 0 again without reset gives a different output (state persisted) ...
  const auto raw0 = g["raw_input"][0].get<std::vector<float>>();
  alignas(8) quadfx::kern::q15_t x0[M::kInputSize];
  M::quantize_input(raw0.data(), x0);
  quadfx::kern::q15_t y[M::kOutputSize];
  M::State copy = st;
  M::forward(x0, copy, y);
  EXPECT_NE(y[0], first_out[0]);
  // ... and after reset() it reproduces step 0 exactly.
  st.reset();
  M::forward(x0, st, y);
  EXPECT_EQ(y[0], first_out[0]);
}

// The test models of tests/codegen/models (seeded GRU int16 / int8 + head, 2-layer LSTM): the
// golden sequence from reset, state persistence and reset(), as target.generated_models runs it.
#define QFX_GOLDEN_SEQUENCE_TEST(test, ns)                                                                   \
  TEST(GeneratedModels, test) {                                                                              \
    namespace g = quadfx::weights::ns::golden;                                                               \
    using M = quadfx::weights::ns::Model;                                                                    \
    static_assert(g::kSequential, "recurrent golden steps are consecutive from reset");                     \
    M::State state;                                                                                          \
    const auto r = quadfx::codegen_test::run_golden_sequence<M>(g::kRawInput, g::kInputQ, g::kOutputQ, state); \
    EXPECT_GE(r.steps, 4);                                                                                   \
    EXPECT_EQ(r.input_mismatches, 0) << "first bad step " << r.first_bad_step;                              \
    EXPECT_EQ(r.output_mismatches, 0) << "first bad step " << r.first_bad_step;                             \
    EXPECT_TRUE(r.state_persists);                                                                           \
    EXPECT_TRUE(r.reset_restores);                                                                           \
  }
QFX_GOLDEN_SEQUENCE_TEST(GruInt16ReproducesGoldenSequenceAndKeepsState, example_gru)
QFX_GOLDEN_SEQUENCE_TEST(GruInt8WithHeadReproducesGoldenSequenceAndKeepsState, example_gru_i8)
QFX_GOLDEN_SEQUENCE_TEST(StackedLstmReproducesGoldenSequenceAndKeepsState, example_lstm2)
#undef QFX_GOLDEN_SEQUENCE_TEST
