// libFuzzer target: the whole generate pipeline in memory (spec + weights + calibration ->
// quantiser -> emitter -> report -> golden header). Input layout:
//   u16 LE n_spec, n_spec bytes of spec JSON, u32 LE n_weights, n_weights bytes of
//   safetensors weights, the rest: the calibration safetensors.
// Only quadfx::codegen::Error may come out; every generated file must pass check_generated.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "fuzz_common.hpp"
#include "quadfx/codegen/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace qc = quadfx::codegen;
  if (size < 6) return 0;
  const std::size_t n_spec = data[0] | (data[1] << 8);
  if (2 + n_spec + 4 > size) return 0;
  const std::uint8_t* w = data + 2 + n_spec;
  const std::size_t n_w = static_cast<std::size_t>(w[0]) | (static_cast<std::size_t>(w[1]) << 8) |
                          (static_cast<std::size_t>(w[2]) << 16) | (static_cast<std::size_t>(w[3]) << 24);
  if (2 + n_spec + 4 + n_w > size) return 0;
  const std::vector<std::uint8_t> spec(data + 2, data + 2 + n_spec), weights(w + 4, w + 4 + n_w),
      calib(w + 4 + n_w, data + size);
  try {
    qc::GenerateOptions o;
    o.strict = (data[0] & 1) != 0;
    quadfx::fuzz::check_generated(qc::generate_model_files_from_bytes("fuzz.spec.json", spec, "fuzz.safetensors", weights,
                                                                      "fuzz.calib.safetensors", calib, o));
  } catch (const qc::Error& e) {
    quadfx::fuzz::check_message(e);  // one printable line
  }
  return 0;
}
