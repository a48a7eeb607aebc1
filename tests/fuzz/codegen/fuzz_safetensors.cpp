// libFuzzer target: the safetensors reader on arbitrary bytes. Expected failures are
// quadfx::codegen::Error; anything else (another exception, a crash, a sanitizer report, a hang)
// is a finding. A file that parses must serialise and parse back to the same tensors.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "fuzz_common.hpp"
#include "quadfx/codegen/error.hpp"
#include "quadfx/codegen/safetensors.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace qc = quadfx::codegen;
  const std::vector<std::uint8_t> bytes(data, data + size);
  try {
    const auto file = qc::parse_safetensors(bytes, "fuzz.safetensors");
    const auto again = qc::parse_safetensors(qc::serialize_safetensors(file.tensors, file.metadata), "again.safetensors");
    if (again.tensors.size() != file.tensors.size()) std::abort();
    for (const auto& kv : file.tensors) {
      const auto& t = again.get(kv.first);
      if (t.shape != kv.second.shape || t.values != kv.second.values || t.dtype != kv.second.dtype) std::abort();
    }
  } catch (const qc::Error& e) {
    quadfx::fuzz::check_message(e);  // one printable line
  }
  return 0;
}
