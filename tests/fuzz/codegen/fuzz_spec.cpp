// libFuzzer target: the model-spec reader on arbitrary text, then resolution against a fixed
// small weights file (MLP 5-4-2 "actor", LSTM "lstm" 5 -> 4 in two layers). Only
// quadfx::codegen::Error may come out.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_common.hpp"
#include "quadfx/codegen/error.hpp"
#include "quadfx/codegen/spec.hpp"

namespace {

quadfx::codegen::TensorFile make_weights() {
  namespace qc = quadfx::codegen;
  qc::TensorFile f;
  f.path = "fixed.safetensors";
  auto put = [&f](const std::string& n, std::vector<std::int64_t> shape) {
    qc::Tensor t;
    t.shape = std::move(shape);
    t.values.resize(static_cast<std::size_t>(t.numel()));
    for (std::size_t i = 0; i < t.values.size(); ++i) t.values[i] = 0.01 * static_cast<double>(i % 17) - 0.08;
    f.tensors[n] = t;
  };
  put("actor.0.weight", {4, 5});
  put("actor.0.bias", {4});
  put("actor.2.weight", {2, 4});
  put("actor.2.bias", {2});
  put("obs_mean", {5});
  for (int k = 0; k < 2; ++k) {
    const std::string s = "_l" + std::to_string(k);
    put("lstm.weight_ih" + s, {16, k == 0 ? 5 : 4});
    put("lstm.weight_hh" + s, {16, 4});
    put("lstm.bias_ih" + s, {16});
    put("lstm.bias_hh" + s, {16});
  }
  return f;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace qc = quadfx::codegen;
  static const qc::TensorFile weights = make_weights();
  try {
    const auto spec = qc::parse_spec_text(std::string(reinterpret_cast<const char*>(data), size), "fuzz.spec.json");
    (void)qc::resolve_model(spec, weights);
  } catch (const qc::Error& e) {
    quadfx::fuzz::check_message(e);  // one printable line
  }
  return 0;
}
