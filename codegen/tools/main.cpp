// quadfx-codegen: safetensors + model spec + calibration set -> generated C++ + report.
//   quadfx-codegen generate weights/example_policy.spec.json weights/decision_table.json
//   quadfx-codegen generate --check weights/*.spec.json weights/decision_table.json
//   quadfx-codegen example --out-dir weights
// See codegen/README.md.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "quadfx/codegen/driver.hpp"
#include "quadfx/codegen/emit_util.hpp"
#include "quadfx/codegen/error.hpp"
#include "quadfx/codegen/example.hpp"

namespace {

using namespace quadfx::codegen;

std::string folder_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}

std::vector<int> parse_sizes(const std::string& text) {
  std::vector<int> sizes;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const auto comma = text.find(',', pos);
    const std::string item = text.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || v < 0 || v > 65535) throw Error("--sizes: '" + item + "' is not a positive size");
    sizes.push_back(static_cast<int>(v));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return sizes;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{std::string("quadfx-codegen v") + kCodegenVersion +
               ": turns PyTorch-named safetensors weights, a model spec and a calibration set into static "
               "fixed-point C++ (<out>/quadfx/weights/<name>.hpp/.cpp) and an accuracy report; also emits the "
               "decision table header."};
  app.require_subcommand(1);

  auto* gen = app.add_subcommand("generate", "Generate (or with --check verify) code for model specs and decision tables");
  std::vector<std::string> inputs;
  std::string out_dir, weights, calibration, kind = "auto";
  bool check = false, strict = true;
  gen->add_option("inputs", inputs,
                  "Model specs and decision tables (JSON; the kind is read from the content, see --kind)")
      ->required()
      ->check(CLI::ExistingFile);
  gen->add_option("--kind", kind, "auto (from the content: a decision table has 'com_height_offset_m', a spec 'weights'), spec or table")
      ->check(CLI::IsMember({"auto", "spec", "table"}))
      ->capture_default_str();
  gen->add_flag("--strict,!--no-strict", strict,
                "A tensor of the weights file the spec does not use is an error (default); --no-strict lists it in the report only");
  gen->add_option("-o,--out-dir", out_dir, "Output folder (default: 'generated' beside each input)");
  gen->add_option("--weights", weights, "Weights file overriding the spec's 'weights' (one spec only)");
  gen->add_option("--calibration", calibration, "Calibration set overriding the spec's 'calibration' (one spec only)");
  gen->add_flag("--check", check, "Regenerate in memory and exit 2 naming every committed file that differs; write nothing");

  auto* ex = app.add_subcommand("example", "Write seeded example models (weights, calibration set, spec) for the pipeline");
  std::string ex_dir = "weights", ex_name, ex_kind, ex_sizes, ex_act = "elu";
  int ex_bits = 16, ex_samples = 0, ex_steps = 50, ex_layers = 1;
  std::uint64_t ex_seed = 0;
  ex->add_option("-o,--out-dir", ex_dir, "Folder for <name>.safetensors, <name>.calib.safetensors, <name>.spec.json")->capture_default_str();
  ex->add_option("--name", ex_name, "Model name (default: write the two standard examples, example_policy and example_estimator)");
  ex->add_option("--kind", ex_kind, "mlp, lstm or gru")->check(CLI::IsMember({"mlp", "lstm", "gru"}));
  ex->add_option("--sizes", ex_sizes, "mlp: input,hidden...,output (e.g. 70,512,256,128,12); lstm/gru: input,hidden,head_output (0: no head)");
  ex->add_option("--layers", ex_layers, "Stacked layers (lstm/gru num_layers)")->check(CLI::Range(1, 16))->capture_default_str();
  ex->add_option("--activation", ex_act, "Hidden activation of an mlp")->check(CLI::IsMember({"elu", "tanh", "relu", "sigmoid"}))->capture_default_str();
  ex->add_option("--weight-bits", ex_bits, "8 or 16")->check(CLI::IsMember({8, 16}))->capture_default_str();
  ex->add_option("--seed", ex_seed, "Random seed (default 1 for the policy, 2 for the estimator)");
  ex->add_option("--samples", ex_samples, "Calibration rows (mlp, default 256) or sequences (lstm/gru, default 16)");
  ex->add_option("--steps", ex_steps, "Steps per calibration sequence (lstm/gru)")->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and friends print as CLI11 does; a usage error is one escaped line (a file name
    // given on the command line may hold a newline or an escape sequence).
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "quadfx-codegen: error: %s (see --help)\n", printable(e.what()).c_str());
    return e.get_exit_code();
  }

  try {
    if (*gen) {
      if ((!weights.empty() || !calibration.empty()) && inputs.size() != 1)
        throw Error("--weights/--calibration apply to exactly one model spec, got " + std::to_string(inputs.size()) + " inputs");
      // Generate everything first: a failure leaves every output untouched.
      std::vector<OutputJob> jobs;
      for (const auto& f : inputs) {
        const std::string dir = out_dir.empty() ? folder_of(f) + "/generated" : out_dir;
        jobs.push_back({f, dir, generate_files(f, kind, GenerateOptions{weights, calibration, strict})});
      }
      check_distinct_outputs(jobs);
      if (check) {
        std::vector<std::string> problems;
        for (const auto& job : jobs)
          for (auto& p : check_outputs(job.dir, job.files)) problems.push_back(std::move(p));
        for (const auto& p : problems) std::fprintf(stderr, "quadfx-codegen: check failed: %s\n", printable(p).c_str());
        if (!problems.empty()) return 2;
        std::printf("quadfx-codegen: %zu input(s) checked, generated files up to date\n", inputs.size());
        return 0;
      }
      const auto written = write_all_outputs(jobs);
      for (const auto& job : jobs)
        for (const auto& f : job.files) {
          const std::string path = job.dir.empty() ? f.name : (job.dir.back() == '/' ? job.dir + f.name : job.dir + "/" + f.name);
          const bool w = std::find(written.begin(), written.end(), path) != written.end();
          std::printf("%s %s\n", w ? "wrote    " : "unchanged", printable(path).c_str());
        }
      return 0;
    }
    if (*ex) {
      std::vector<ExampleOptions> todo;
      if (ex_name.empty() && ex_kind.empty()) {
        ExampleOptions p;
        p.name = "example_policy";
        p.kind = "mlp";
        p.sizes = {58, 256, 128, 64, 12};
        p.weight_bits = 8;
        p.seed = ex_seed ? ex_seed : 1;
        p.calib_samples = ex_samples ? ex_samples : 256;
        ExampleOptions e;
        e.name = "example_estimator";
        e.kind = "lstm";
        e.sizes = {64, 64, 1};  // fw::kEstimatorInputSize
        e.weight_bits = 16;
        e.seed = ex_seed ? ex_seed + 1 : 2;
        e.calib_samples = ex_samples ? ex_samples : 16;
        e.calib_steps = ex_steps;
        todo = {p, e};
      } else {
        if (ex_name.empty() || ex_kind.empty() || ex_sizes.empty()) throw Error("example: give --name, --kind and --sizes together");
        ExampleOptions o;
        o.name = ex_name;
        o.kind = ex_kind;
        o.sizes = parse_sizes(ex_sizes);
        o.activation = ex_act;
        o.weight_bits = ex_bits;
        o.seed = ex_seed ? ex_seed : 1;
        o.calib_samples = ex_samples ? ex_samples : (ex_kind == "mlp" ? 256 : 16);
        o.layers = ex_layers;
        o.calib_steps = ex_steps;
        todo = {o};
      }
      for (const auto& o : todo) {
        write_example(o, ex_dir);
        std::printf("wrote %s/%s.{safetensors,calib.safetensors,spec.json}\n", ex_dir.c_str(), o.name.c_str());
      }
      return 0;
    }
  } catch (const Error& e) {  // already one printable line
    std::fprintf(stderr, "quadfx-codegen: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "quadfx-codegen: error: %s\n", printable(e.what()).c_str());
    return 1;
  }
  return 0;
}
