#include "quadfx/codegen/driver.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <unistd.h>
#include <system_error>
#include <sstream>

#include "quadfx/codegen/decision_table.hpp"
#include "quadfx/codegen/emit.hpp"
#include "quadfx/codegen/emit_util.hpp"
#include "quadfx/codegen/error.hpp"
#include "quadfx/codegen/report.hpp"
#include "quadfx/codegen/safetensors.hpp"
#include "quadfx/codegen/spec.hpp"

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
  const auto weights_bytes = read_safetensors_bytes(weights_path);
  const auto calib_bytes = read_safetensors_bytes(calib_path);
  return generate_model_files_from_bytes(spec_path, spec_bytes, weights_path, weights_bytes, calib_path, calib_bytes, options);
}

std::vector<OutputFile> generate_model_files_from_bytes(const std::string& spec_path, const std::vector<std::uint8_t>& spec_bytes,
                                                        const std::string& weights_path, const std::vector<std::uint8_t>& weights_bytes,
                                                        const std::string& calib_path, const std::vector<std::uint8_t>& calib_bytes,
                                                        const GenerateOptions& options) {
  const ModelSpec spec = parse_spec_text(std::string(spec_bytes.begin(), spec_bytes.end()), spec_path);
  const TensorFile weights = parse_safetensors(weights_bytes, weights_path);
  const FloatModel fm(resolve_model(spec, weights));
  if (options.strict && !fm.model().unused_tensors.empty()) {
    std::string list;
    for (const auto& n : fm.model().unused_tensors) list += (list.empty() ? "" : ", ") + n;
    fail_tensor(weights_path, fm.model().unused_tensors.front(),
                "not used by the spec " + spec_path + " (unused: " + list +
                    "); add the layer to the spec, or pass --no-strict to generate without it");
  }
  const Calibration calib = calibration_from_tensor(parse_safetensors(calib_bytes, calib_path).get("inputs"), calib_path,
                                                    spec.input_size, fm.has_lstm());
  const QuantModel q = quantize_model(fm, calib);
  const Evaluation ev = evaluate(fm, q, calib);

  EmitInputs in;
  in.digests = {{"spec", digest_of(spec_path, spec_bytes)},
                {"weights", digest_of(weights_path, weights_bytes)},
                {"calibration", digest_of(calib_path, calib_bytes)}};
  in.comment = spec.comment;
  std::vector<OutputFile> files;
  files.push_back({generated_include_path(spec.name + ".hpp"), emit_model_header(q, fm.model(), in)});
  files.push_back({generated_include_path(spec.name + ".cpp"), emit_model_source(q, fm.model(), in)});
  files.push_back({spec.name + ".report.md", report_markdown(q, fm.model(), ev, in)});
  files.push_back({spec.name + ".report.json", report_json(q, fm.model(), ev, in)});
  files.push_back({generated_include_path(spec.name + ".golden.hpp"), emit_golden_header(q, ev, in)});
  return files;
}

std::vector<OutputFile> generate_table_files(const std::string& table_path) {
  const auto bytes = read_file_bytes(table_path);
  const DecisionTable t = parse_decision_table_text(std::string(bytes.begin(), bytes.end()), table_path);
  return {{generated_include_path(t.name + ".hpp"), emit_decision_table_header(t, digest_of(table_path, bytes))}};
}

std::vector<OutputFile> generate_files(const std::string& path, const std::string& kind, const GenerateOptions& options) {
  InputKind k = InputKind::ModelSpec;
  if (kind == "table") {
    k = InputKind::DecisionTable;
  } else if (kind != "spec") {
    const auto bytes = read_file_bytes(path);
    k = detect_input_kind(std::string(bytes.begin(), bytes.end()), path);
  }
  return k == InputKind::ModelSpec ? generate_model_files(path, options) : generate_table_files(path);
}

void check_distinct_outputs(const std::vector<OutputJob>& jobs) {
  std::map<std::string, std::string> owner;  // normalised output path -> input
  for (const auto& job : jobs)
    for (const auto& f : job.files) {
      const std::string path = std::filesystem::absolute(join(job.dir, f.name)).lexically_normal().string();
      const auto [it, fresh] = owner.emplace(path, job.input);
      if (!fresh)
        fail(job.input, "writes " + join(job.dir, f.name) + ", which " + it->second +
                            " writes too (two inputs with the same name into one folder); rename one of them");
    }
}

std::vector<std::string> write_all_outputs(const std::vector<OutputJob>& jobs) {
  struct Pending {
    std::string path, tmp;
  };
  std::vector<Pending> pending;
  std::vector<std::filesystem::path> created;  // folders this call made, parents first
  // On any failure: every temporary file and every folder made here goes, so nothing new remains.
  auto discard = [&] {
    for (const auto& p : pending) std::remove(p.tmp.c_str());
    for (auto it = created.rbegin(); it != created.rend(); ++it) {
      std::error_code ec;
      std::filesystem::remove(*it, ec);  // empty by now; a folder something else filled stays
    }
  };
  // create_directories, remembering each level that did not exist.
  auto make_folder = [&](const std::string& dir) {
    std::vector<std::filesystem::path> missing;
    for (std::filesystem::path p = std::filesystem::path(dir).lexically_normal(); !p.empty(); p = p.parent_path()) {
      std::error_code ec;
      if (std::filesystem::exists(std::filesystem::symlink_status(p, ec))) break;
      missing.push_back(p);
      if (p == p.parent_path()) break;
    }
    for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
      std::error_code ec;
      if (!std::filesystem::create_directory(*it, ec) && ec) fail(dir, "cannot create output folder: " + ec.message() + "; nothing was written");
      created.push_back(*it);
    }
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) fail(dir, "output folder is not a folder; nothing was written");
  };
  std::vector<std::string> written;
  try {
    for (const auto& job : jobs) {
      if (!job.dir.empty()) make_folder(job.dir);
      for (const auto& f : job.files) {
        const std::string path = join(job.dir, f.name);
        // The include folder below the output folder (kGeneratedIncludeDir), made the same way.
        const std::string folder = std::filesystem::path(path).parent_path().string();
        if (!folder.empty()) make_folder(folder);
        std::error_code ec;
        const auto st = std::filesystem::symlink_status(path, ec);
        if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
          fail(path, "exists and is not a regular file; nothing was written");
        std::string old;
        if (read_existing(path, old) && old == f.content) continue;
        const std::string tmp = path + ".tmp." + std::to_string(::getpid());
        pending.push_back({path, tmp});
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) fail(path, std::string("cannot create temporary file '") + tmp + "': " + std::strerror(errno) + "; nothing was written");
        out.write(f.content.data(), static_cast<std::streamsize>(f.content.size()));
        out.close();
        if (!out) fail(path, "write error on temporary file '" + tmp + "'; nothing was written");
      }
    }
    // Every temporary is complete: rename them into place. A rename fails only on an odd file
    // system (the folder and file were checked above); the ones before it stay renamed.
    for (std::size_t i = 0; i < pending.size(); ++i) {
      if (std::rename(pending[i].tmp.c_str(), pending[i].path.c_str()) != 0) {
        const std::string why = std::strerror(errno);
        pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(i));
        if (!written.empty()) created.clear();  // folders now hold renamed outputs
        fail(pending.front().path, "cannot rename temporary file into place: " + why +
                                       (written.empty() ? std::string("; nothing was written") : "; written before: " + written.front() + " ..."));
      }
      written.push_back(pending[i].path);
    }
  } catch (...) {
    discard();
    throw;
  }
  return written;
}

std::vector<std::string> write_outputs(const std::string& dir, const std::vector<OutputFile>& files) {
  return write_all_outputs({OutputJob{"", dir, files}});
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
