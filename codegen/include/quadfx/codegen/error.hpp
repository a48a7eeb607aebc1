// One error type for every host-side failure of quadfx-codegen: the message always names the
// file (and, where there is one, the tensor or spec field) so the user can fix the input.
// Messages are one line of printable ASCII whatever the input holds: names and strings from an
// input are quoted ('...') where they are embedded, and the whole message goes through
// printable(), so a newline or a terminal escape sequence in a tensor name shows as \x0a / \x1b.
#pragma once

#include <cstdio>
#include <stdexcept>
#include <string>

namespace quadfx::codegen {

/// Printable ASCII (0x20..0x7e) kept; anything else (newline, escape and other control
/// characters, bytes >= 0x80) and the backslash itself written as \xNN. One line, every byte visible.
inline std::string printable(const std::string& s) {
  std::string o;
  o.reserve(s.size());
  for (char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      o.push_back(ch);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      o += buf;
    }
  }
  return o;
}

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(printable(what)) {}
  /// `context` (raw, escaped here) + ": " + an Error's message (already printable, kept as is).
  Error(const std::string& context, const Error& inner) : std::runtime_error(printable(context) + ": " + inner.what()) {}
};

/// A number for a message: 6 significant digits ("1e+308", "0.5"), not std::to_string's 309.
inline std::string num_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

/// "<file>: <message>" or "<file>: tensor '<tensor>': <message>".
[[noreturn]] inline void fail(const std::string& file, const std::string& message) {
  throw Error(file + ": " + message);
}
[[noreturn]] inline void fail_tensor(const std::string& file, const std::string& tensor,
                                     const std::string& message) {
  throw Error(file + ": tensor '" + tensor + "': " + message);
}

}  // namespace quadfx::codegen
