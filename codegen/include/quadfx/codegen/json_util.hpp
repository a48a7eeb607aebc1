// JSON parsing for the readers (specs, decision tables, safetensors headers): every nlohmann
// exception, including out_of_range for a number like 1e999, becomes an Error naming the file,
// and a key given twice in one object is refused by name (nlohmann would keep the last one).
#pragma once

#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "quadfx/codegen/error.hpp"

namespace quadfx::codegen {

/// Parses [begin, end); `what` names the text in messages ("header", "file").
template <typename It>
nlohmann::json parse_json_strict(It begin, It end, const std::string& path, const char* what) {
  std::vector<std::set<std::string>> keys;  // one set per open object
  const nlohmann::json::parser_callback_t check = [&](int, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using E = nlohmann::json::parse_event_t;
    if (event == E::object_start) {
      keys.emplace_back();
    } else if (event == E::object_end) {
      keys.pop_back();
    } else if (event == E::key && !keys.empty()) {
      const std::string& k = parsed.get_ref<const std::string&>();
      if (!keys.back().insert(k).second) fail(path, std::string(what) + ": duplicate key '" + k + "'");
    }
    return true;
  };
  try {
    return nlohmann::json::parse(begin, end, check);
  } catch (const nlohmann::json::exception& e) {
    fail(path, std::string(what) + " is not valid JSON: " + e.what());
  }
}

inline nlohmann::json parse_json_text(const std::string& text, const std::string& path, const char* what) {
  return parse_json_strict(text.begin(), text.end(), path, what);
}

}  // namespace quadfx::codegen
