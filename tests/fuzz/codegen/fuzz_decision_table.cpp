// libFuzzer target: the decision-table reader and emitter on arbitrary text. Only
// quadfx::codegen::Error may come out; an emitted header must pass check_generated.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_common.hpp"
#include "quadfx/codegen/decision_table.hpp"
#include "quadfx/codegen/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace qc = quadfx::codegen;
  try {
    const auto t = qc::parse_decision_table_text(std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
    quadfx::fuzz::check_generated({{t.name + ".hpp", qc::emit_decision_table_header(t, "fuzz.json sha256 0")}});
    (void)t.lookup(0.3, 1.0);
  } catch (const qc::Error& e) {
    quadfx::fuzz::check_message(e);  // one printable line
  }
  return 0;
}
