// Shared by the codegen fuzz targets: what every generated file must satisfy, whatever the input.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>

#include "quadfx/codegen/driver.hpp"
#include "quadfx/codegen/emit_util.hpp"

namespace quadfx::fuzz {

/// Aborts (a libFuzzer finding) when a generated file could not compile as intended: a
/// non-finite float literal, a line injected outside a comment, or a name that is not a file
/// name inside the output folder.
inline void check_generated(const std::vector<codegen::OutputFile>& files) {
  for (const auto& f : files) {
    const auto dot = f.name.find('.');
    if (dot == std::string::npos || !codegen::is_cpp_identifier(f.name.substr(0, dot)) || f.name.find('/') != std::string::npos) {
      std::fprintf(stderr, "bad output name '%s'\n", f.name.c_str());
      std::abort();
    }
    for (const char* bad : {"inff", "nanf", "\n#error injected"})
      if (f.content.find(bad) != std::string::npos) {
        std::fprintf(stderr, "%s contains '%s'\n", f.name.c_str(), bad);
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
