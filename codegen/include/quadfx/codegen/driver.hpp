// The pipeline behind quadfx-codegen: inputs -> all output files in memory -> write or check.
// Nothing is written unless every file of every input was generated without error; each file
// is written through a temp file + rename, and only when its bytes change.
#pragma once

#include <cstdint>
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
  bool strict = true;       // a tensor of the weights file the spec does not use is an error
};

/// Generated files of one input, bound for one output folder.
struct OutputJob {
  std::string input;        // the input file (for messages)
  std::string dir;
  std::vector<OutputFile> files;
};

/// Files for any `generate` input: the kind (model spec or decision table) is read from the
/// content ("auto"), or forced by `kind` = "spec" / "table".
std::vector<OutputFile> generate_files(const std::string& path, const std::string& kind, const GenerateOptions& options);

/// Refuses two inputs that would write the same output file (same name in the same folder).
void check_distinct_outputs(const std::vector<OutputJob>& jobs);

/// Writes every file that differs from what is on disk, all or nothing: first every new
/// content goes to a temporary file beside its destination; only when all of them are
/// complete are they renamed into place. On any error the temporaries are removed and no
/// destination has changed. Returns the paths written.
std::vector<std::string> write_all_outputs(const std::vector<OutputJob>& jobs);

/// <name>.hpp, <name>.cpp, <name>.report.md, <name>.report.json, <name>.golden.hpp for one spec.
std::vector<OutputFile> generate_model_files(const std::string& spec_path, const GenerateOptions& options = {});
/// The same from bytes already read (the fuzz target drives this): paths only name the files in
/// messages and digests.
std::vector<OutputFile> generate_model_files_from_bytes(const std::string& spec_path, const std::vector<std::uint8_t>& spec_bytes,
                                                        const std::string& weights_path, const std::vector<std::uint8_t>& weights_bytes,
                                                        const std::string& calib_path, const std::vector<std::uint8_t>& calib_bytes,
                                                        const GenerateOptions& options = {});
/// <name>.hpp for a decision table JSON.
std::vector<OutputFile> generate_table_files(const std::string& table_path);

/// write_all_outputs for one folder.
std::vector<std::string> write_outputs(const std::string& dir, const std::vector<OutputFile>& files);
/// One message per file that is missing or differs ("<path>: differs from a fresh generation").
std::vector<std::string> check_outputs(const std::string& dir, const std::vector<OutputFile>& files);

}  // namespace quadfx::codegen
