// JSON parsing for the readers (specs, decision tables): every nlohmann exception, including
// out_of_range for a number like 1e999, becomes an Error naming the file.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "quadfx/codegen/error.hpp"

namespace quadfx::codegen {

inline nlohmann::json parse_json_text(const std::string& text, const std::string& path, const char* what) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    fail(path, std::string(what) + " is not valid JSON: " + e.what());
  }
}

}  // namespace quadfx::codegen
