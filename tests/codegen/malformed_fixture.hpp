// The fixture of the malformed-input tests of quadfx-codegen (test_malformed.cpp,
// test_malformed_values.cpp): a scratch folder with a good model, the tool run as a process,
// its exit code, one-line message and the folder's contents after the run.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>

#include "quadfx/codegen/example.hpp"
#include "quadfx/codegen/safetensors.hpp"

namespace fs = std::filesystem;
namespace qc = quadfx::codegen;

namespace malformed_test {

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void spit(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << s;
}

// Every file below dir (the generated C++ is in quadfx/weights/), by path relative to dir.
inline std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) m[fs::relative(e.path(), dir).string()] = slurp(e.path());
  return m;
}

struct ToolRun {
  int status = -1;
  std::string output;
};

inline ToolRun run_codegen(const std::string& args, const fs::path& log) {
  const std::string cmd = std::string("'") + QUADFX_CODEGEN_EXE + "' " + args + " > '" + log.string() + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  ToolRun r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.output = slurp(log);
  return r;
}

class Malformed : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/quadfx-malformed-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    out_ = dir_ / "out";
    gen_ = out_ / "quadfx" / "weights";
    fs::create_directories(gen_);
    qc::ExampleOptions o;
    o.name = "m";
    o.kind = "mlp";
    o.sizes = {5, 4, 2};
    o.calib_samples = 16;
    qc::write_example(o, dir_.string());
    weights_ = dir_ / "m.safetensors";
    calib_ = dir_ / "m.calib.safetensors";
    spec_ = dir_ / "m.spec.json";
    // Previous outputs that a failed run must leave untouched.
    spit(gen_ / "m.hpp", "// previous m.hpp\n");
    spit(gen_ / "m.cpp", "// previous m.cpp\n");
    before_ = snapshot(out_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs the tool and checks the contract; returns the message for case-specific checks.
  std::string expect_rejected(const fs::path& bad_file, const std::string& tensor, const std::string& what,
                              const std::string& inputs = "") {
    const ToolRun r = run_codegen("generate -o '" + out_.string() + "' " + (inputs.empty() ? "'" + spec_.string() + "'" : inputs),
                                  dir_ / "log.txt");
    EXPECT_NE(r.status, 0) << r.output;
    EXPECT_NE(r.output.find(bad_file.string()), std::string::npos) << "message names the file: " << r.output;
    if (!tensor.empty()) {
      EXPECT_NE(r.output.find("tensor '" + tensor + "'"), std::string::npos) << "names the tensor: " << r.output;
    }
    EXPECT_NE(r.output.find(what), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one message: " << r.output;
    EXPECT_EQ(snapshot(out_), before_) << "output folder changed";
    return r.output;
  }

  std::map<std::string, qc::Tensor> weights() { return qc::read_safetensors(weights_.string()).tensors; }

  // Generates into out_ and returns the tool's output; the run must succeed.
  std::string expect_generated(const std::string& inputs = "") {
    const ToolRun r = run_codegen("generate -o '" + out_.string() + "' " + (inputs.empty() ? "'" + spec_.string() + "'" : inputs),
                                  dir_ / "log.txt");
    EXPECT_EQ(r.status, 0) << r.output;
    before_ = snapshot(out_);  // the new state a later failing run must leave untouched
    return r.output;
  }
  // Replaces the first occurrence of `from` in the spec.
  void edit_spec(const std::string& from, const std::string& to) {
    std::string s = slurp(spec_);
    const auto pos = s.find(from);
    ASSERT_NE(pos, std::string::npos) << from;
    s.replace(pos, from.size(), to);
    spit(spec_, s);
  }
  // A safetensors file with a hand-written header and `data` bytes.
  static std::string raw_safetensors(const std::string& header, const std::string& data) {
    std::string h = header;
    while (h.size() % 8) h.push_back(' ');
    std::string out;
    for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((h.size() >> (8 * i)) & 0xff));
    return out + h + data;
  }

  fs::path dir_, out_, gen_, weights_, calib_, spec_;  // gen_: out_/quadfx/weights, the C++
  std::map<std::string, std::string> before_;
};

}  // namespace malformed_test

using namespace malformed_test;  // NOLINT: the tests name the fixture and helpers plainly
