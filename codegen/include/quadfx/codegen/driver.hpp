// The pipeline behind quadfx-codegen: inputs -> all output files in memory -> write or check.
// Nothing is written unless every file of every input was generated without error; each file
// is written through a temp file + rename, and only when its bytes change.
#pragma once

#include <string>
#include <vector>

namespace quadfx::codegen {

struct OutputFile {
  std::string name;     // file name inside the output folder
  std::string content;
};

struct GenerateOptions {
  std::string weights;      // overrides the spec's weights file
  std::string calibration;  // overrides the spec's calibration file
};

/// <name>.hpp, <name>.cpp, <name>.report.md, <name>.report.json, <name>.golden.hpp for one spec.
std::vector<OutputFile> generate_model_files(const std::string& spec_path, const GenerateOptions& options = {});
/// <name>.hpp for a decision table JSON.
std::vector<OutputFile> generate_table_files(const std::string& table_path);

/// Writes files that differ from what is on disk; returns the paths written.
std::vector<std::string> write_outputs(const std::string& dir, const std::vector<OutputFile>& files);
/// One message per file that is missing or differs ("<path>: differs from a fresh generation").
std::vector<std::string> check_outputs(const std::string& dir, const std::vector<OutputFile>& files);

}  // namespace quadfx::codegen
