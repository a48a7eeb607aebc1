// Malformed-input corpus: each bad input gives ONE clear message naming the file and the tensor,
// a non-zero exit status, and leaves the output folder exactly as it was.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "quadfx/codegen/example.hpp"
#include "quadfx/codegen/safetensors.hpp"

namespace fs = std::filesystem;
namespace qc = quadfx::codegen;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void spit(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << s;
}

std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::directory_iterator(dir)) m[e.path().filename().string()] = slurp(e.path());
  return m;
}

struct ToolRun {
  int status = -1;
  std::string output;
};

ToolRun run_codegen(const std::string& args, const fs::path& log) {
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
    fs::create_directories(out_);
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
    spit(out_ / "m.hpp", "// previous m.hpp\n");
    spit(out_ / "m.cpp", "// previous m.cpp\n");
    before_ = snapshot(out_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs the tool and checks the contract; returns the message for case-specific checks.
  std::string expect_rejected(const fs::path& bad_file, const std::string& tensor, const std::string& what) {
    const ToolRun r = run_codegen("generate -o '" + out_.string() + "' '" + spec_.string() + "'", dir_ / "log.txt");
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

  fs::path dir_, out_, weights_, calib_, spec_;
  std::map<std::string, std::string> before_;
};

}  // namespace

TEST_F(Malformed, GoodInputGeneratesAndIsThenUpToDate) {
  const ToolRun r = run_codegen("generate -o '" + out_.string() + "' '" + spec_.string() + "'", dir_ / "log.txt");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(out_ / "m.report.json"));
  EXPECT_NE(slurp(out_ / "m.hpp"), before_["m.hpp"]);
  for (const auto& e : fs::directory_iterator(out_)) EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  const ToolRun c = run_codegen("generate --check -o '" + out_.string() + "' '" + spec_.string() + "'", dir_ / "log.txt");
  EXPECT_EQ(c.status, 0) << c.output;
  // Regenerating gives the same bytes.
  const auto gen1 = snapshot(out_);
  ASSERT_EQ(run_codegen("generate -o '" + out_.string() + "' '" + spec_.string() + "'", dir_ / "log.txt").status, 0);
  EXPECT_EQ(snapshot(out_), gen1);
  // An edited generated file fails --check, naming it.
  spit(out_ / "m.cpp", slurp(out_ / "m.cpp") + "// edited\n");
  const ToolRun d = run_codegen("generate --check -o '" + out_.string() + "' '" + spec_.string() + "'", dir_ / "log.txt");
  EXPECT_NE(d.status, 0);
  EXPECT_NE(d.output.find((out_ / "m.cpp").string() + ": differs"), std::string::npos) << d.output;
}

TEST_F(Malformed, TruncatedFile) {
  spit(weights_, slurp(weights_).substr(0, 5));
  expect_rejected(weights_, "", "truncated");
}

TEST_F(Malformed, TruncatedData) {
  const std::string s = slurp(weights_);
  spit(weights_, s.substr(0, s.size() - 3));
  expect_rejected(weights_, "", "");
}

TEST_F(Malformed, HeaderLengthPastTheEnd) {
  std::string s = slurp(weights_);
  s[5] = '\x01';  // header length += 2^40
  spit(weights_, s);
  expect_rejected(weights_, "", "past the end");
}

TEST_F(Malformed, NonJsonHeader) {
  std::string s = slurp(weights_);
  s[8] = '#';  // the header's opening brace
  spit(weights_, s);
  expect_rejected(weights_, "", "not valid JSON");
}

TEST_F(Malformed, UnsupportedDtype) {
  std::string s = slurp(weights_);
  const auto pos = s.find("\"F32\"");  // first tensor in sorted order: actor.0.bias
  ASSERT_NE(pos, std::string::npos);
  s.replace(pos, 5, "\"I32\"");
  spit(weights_, s);
  expect_rejected(weights_, "actor.0.bias", "unsupported dtype 'I32'");
}

TEST_F(Malformed, MissingTensor) {
  auto w = weights();
  w.erase("actor.2.weight");
  qc::write_safetensors(weights_.string(), w);
  expect_rejected(weights_, "actor.2.weight", "missing");
}

TEST_F(Malformed, ShapeNotMatchingTheSpec) {
  auto w = weights();
  auto& t = w["actor.0.weight"];
  t.shape = {4, 6};
  t.values.assign(24, 0.1);
  qc::write_safetensors(weights_.string(), w);
  expect_rejected(weights_, "actor.0.weight", "input_size is 5");
}

TEST_F(Malformed, NaNInWeights) {
  auto w = weights();
  w["actor.2.weight"].values[3] = std::numeric_limits<double>::quiet_NaN();
  qc::write_safetensors(weights_.string(), w);
  expect_rejected(weights_, "actor.2.weight", "element 3 is NaN");
}

TEST_F(Malformed, InfInWeights) {
  auto w = weights();
  w["actor.0.bias"].values[1] = -std::numeric_limits<double>::infinity();
  qc::write_safetensors(weights_.string(), w);
  expect_rejected(weights_, "actor.0.bias", "element 1 is Inf");
}

TEST_F(Malformed, CalibrationWidthNotMatchingTheInput) {
  qc::Tensor x;
  x.shape = {3, 6};
  x.values.assign(18, 0.5);
  qc::write_safetensors(calib_.string(), {{"inputs", x}});
  expect_rejected(calib_, "inputs", "calibration width 6 does not match the model's input_size 5");
}

TEST_F(Malformed, CalibrationWithoutInputs) {
  qc::Tensor x;
  x.shape = {3, 5};
  x.values.assign(15, 0.5);
  qc::write_safetensors(calib_.string(), {{"observations", x}});
  expect_rejected(calib_, "inputs", "missing");
}

TEST_F(Malformed, BadSpecField) {
  std::string s = slurp(spec_);
  const auto pos = s.find("\"elu\"");
  ASSERT_NE(pos, std::string::npos);
  s.replace(pos, 5, "\"gelu\"");
  spit(spec_, s);
  expect_rejected(spec_, "", "unknown activation 'gelu'");
}

TEST_F(Malformed, OneBadSpecAmongGoodOnesWritesNothing) {
  qc::ExampleOptions o;
  o.name = "good";
  o.kind = "mlp";
  o.sizes = {3, 2};
  o.calib_samples = 4;
  qc::write_example(o, dir_.string());
  spit(weights_, "short");
  const ToolRun r = run_codegen("generate -o '" + out_.string() + "' '" + (dir_ / "good.spec.json").string() + "' '" + spec_.string() + "'",
                            dir_ / "log.txt");
  EXPECT_NE(r.status, 0);
  EXPECT_EQ(snapshot(out_), before_) << "the good model must not be written either";
}
