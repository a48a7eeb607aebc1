// One error type for every host-side failure of quadfx-codegen: the message always names the
// file (and, where there is one, the tensor or spec field) so the user can fix the input.
#pragma once

#include <cstdio>
#include <stdexcept>
#include <string>

namespace quadfx::codegen {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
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
