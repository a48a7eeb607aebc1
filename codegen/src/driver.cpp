#include "quadfx/codegen/driver.hpp"

#include <filesystem>
#include <fstream>
#include <system_error>
#include <sstream>

#include "quadfx/codegen/decision_table.hpp"
#include "quadfx/codegen/emit.hpp"
#include "quadfx/codegen/emit_util.hpp"
#include "quadfx/codegen/error.hpp"
#include "quadfx/codegen/report.hpp"
#include "quadfx/codegen/safetensors.hpp"

namespace quadfx::codegen {

namespace {

std::string digest_of(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  return base_name(path) + " sha256 " + sha256_hex(bytes);
}

bool read_existing(const std::string& path, std::string& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream ss;
  ss << in.rdbuf();
  out = ss.str();
  return true;
}

std::string join(const std::string& dir, const std::string& name) {
  if (dir.empty()) return name;
  return dir.back() == '/' ? dir + name : dir + "/" + name;
}

}  // namespace

std::vector<OutputFile> generate_model_files(const std::string& spec_path, const GenerateOptions& options) {
  const auto spec_bytes = read_file_bytes(spec_path);
  const ModelSpec spec = parse_spec_text(std::string(spec_bytes.begin(), spec_bytes.end()), spec_path);
  const std::string weights_path = options.weights.empty() ? spec.weights_path() : options.weights;
  const std::string calib_path = options.calibration.empty() ? spec.calibration_path() : options.calibration;
  if (calib_path.empty()) fail(spec_path, "no calibration set: give field 'calibration' or --calibration");
  const auto weights_bytes = read_file_bytes(weights_path);
  const TensorFile weights = parse_safetensors(weights_bytes, weights_path);
  const FloatModel fm(resolve_model(spec, weights));
  const auto calib_bytes = read_file_bytes(calib_path);
  const Calibration calib = read_calibration(calib_path, spec.input_size);
  const QuantModel q = quantize_model(fm, calib);
  const Evaluation ev = evaluate(fm, q, calib);

  EmitInputs in;
  in.digests = {{"spec", digest_of(spec_path, spec_bytes)},
                {"weights", digest_of(weights_path, weights_bytes)},
                {"calibration", digest_of(calib_path, calib_bytes)}};
  std::vector<OutputFile> files;
  files.push_back({spec.name + ".hpp", emit_model_header(q, fm.model(), in)});
  files.push_back({spec.name + ".cpp", emit_model_source(q, fm.model(), in)});
  files.push_back({spec.name + ".report.md", report_markdown(q, fm.model(), ev, in)});
  files.push_back({spec.name + ".report.json", report_json(q, fm.model(), ev, in)});
  files.push_back({spec.name + ".golden.hpp", emit_golden_header(q, ev, in)});
  return files;
}

std::vector<OutputFile> generate_table_files(const std::string& table_path) {
  const auto bytes = read_file_bytes(table_path);
  const DecisionTable t = parse_decision_table_text(std::string(bytes.begin(), bytes.end()), table_path);
  return {{t.name + ".hpp", emit_decision_table_header(t, digest_of(table_path, bytes))}};
}

std::vector<std::string> write_outputs(const std::string& dir, const std::vector<OutputFile>& files) {
  std::vector<std::string> written;
  if (!dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) fail(dir, "cannot create output folder: " + ec.message());
  }
  for (const auto& f : files) {
    const std::string path = join(dir, f.name);
    std::string old;
    if (read_existing(path, old) && old == f.content) continue;
    write_file_atomic(path, f.content);
    written.push_back(path);
  }
  return written;
}

std::vector<std::string> check_outputs(const std::string& dir, const std::vector<OutputFile>& files) {
  std::vector<std::string> problems;
  for (const auto& f : files) {
    const std::string path = join(dir, f.name);
    std::string old;
    if (!read_existing(path, old)) problems.push_back(path + ": missing (run quadfx-codegen generate)");
    else if (old != f.content) problems.push_back(path + ": differs from a fresh generation (regenerate with quadfx-codegen generate)");
  }
  return problems;
}

}  // namespace quadfx::codegen
