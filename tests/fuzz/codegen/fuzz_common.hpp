// Shared by the codegen fuzz targets: what every generated file must satisfy, whatever the input.
#pragma once

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "quadfx/codegen/driver.hpp"
#include "quadfx/codegen/emit.hpp"
#include "quadfx/codegen/emit_util.hpp"
#include "quadfx/codegen/error.hpp"

namespace quadfx::fuzz {

/// Aborts (a libFuzzer finding) when a refusal is not one line of printable ASCII: a newline,
/// an escape sequence or any other byte outside 0x20..0x7e that came from the input unescaped.
inline void check_message(const codegen::Error& e) {
  for (const char* p = e.what(); *p != '\0'; ++p) {
    const auto c = static_cast<unsigned char>(*p);
    if (c < 0x20 || c > 0x7e) {
      std::fprintf(stderr, "error message with byte 0x%02x at %td: %s\n", c, p - e.what(), e.what());
      std::abort();
    }
  }
}

/// Aborts (a libFuzzer finding) when a generated file could not compile as intended: a
/// non-finite float literal, a line injected outside a comment, or a name that is not a file
/// name inside the output folder or its include folder (codegen::kGeneratedIncludeDir).
inline void check_generated(const std::vector<codegen::OutputFile>& files) {
  for (const auto& f : files) {
    const std::string include_dir = std::string(codegen::kGeneratedIncludeDir) + "/";
    const std::string file = f.name.compare(0, include_dir.size(), include_dir) == 0 ? f.name.substr(include_dir.size()) : f.name;
    const auto dot = file.find('.');
    if (dot == std::string::npos || !codegen::is_cpp_identifier(file.substr(0, dot)) || file.find('/') != std::string::npos) {
      std::fprintf(stderr, "bad output name '%s'\n", f.name.c_str());
      std::abort();
    }
    // A non-finite literal is the token `inff` / `nanf`; inside a longer identifier (a table
    // named decisionanfn_table) it is a name, not a literal.
    auto ident = [](char ch) { return std::isalnum(static_cast<unsigned char>(ch)) != 0 || ch == '_'; };
    for (const char* bad : {"inff", "nanf"}) {
      const std::string token(bad);
      for (std::size_t at = f.content.find(token); at != std::string::npos; at = f.content.find(token, at + 1)) {
        const bool before = at > 0 && ident(f.content[at - 1]);
        const bool after = at + token.size() < f.content.size() && ident(f.content[at + token.size()]);
        if (!before && !after) {
          std::fprintf(stderr, "%s contains the literal '%s'\n", f.name.c_str(), bad);
          std::abort();
        }
      }
    }
    if (f.content.find("\n#error injected") != std::string::npos) {
      std::fprintf(stderr, "%s contains an injected #error line\n", f.name.c_str());
      std::abort();
    }
    const bool code = f.name.size() > 4 && (f.name.compare(f.name.size() - 4, 4, ".hpp") == 0 ||
                                             f.name.compare(f.name.size() - 4, 4, ".cpp") == 0);
    std::size_t pos = 0;  // every '#' directive line of C++ is one the emitter writes
    while (code && (pos = f.content.find("\n#", pos)) != std::string::npos) {
      ++pos;
      const std::string line = f.content.substr(pos, f.content.find('\n', pos) - pos);
      if (line.rfind("#include ", 0) != 0 && line.rfind("#pragma once", 0) != 0 && line.rfind("#if ", 0) != 0 &&
          line.rfind("#endif", 0) != 0 && line.rfind("#error \"", 0) != 0) {
        std::fprintf(stderr, "%s: unexpected directive line '%s'\n", f.name.c_str(), line.c_str());
        std::abort();
      }
    }
  }
}

}  // namespace quadfx::fuzz
