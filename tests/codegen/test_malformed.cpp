// Malformed-input corpus: each bad input gives ONE clear message naming the file and the tensor,
// a non-zero exit status, and leaves the output folder exactly as it was.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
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

// Every file below dir (the generated C++ is in quadfx/weights/), by path relative to dir.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) m[fs::relative(e.path(), dir).string()] = slurp(e.path());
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

}  // namespace

TEST_F(Malformed, GoodInputGeneratesAndIsThenUpToDate) {
  const ToolRun r = run_codegen("generate -o '" + out_.string() + "' '" + spec_.string() + "'", dir_ / "log.txt");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(out_ / "m.report.json"));
  EXPECT_NE(slurp(gen_ / "m.hpp"), before_["quadfx/weights/m.hpp"]);
  for (const auto& e : fs::recursive_directory_iterator(out_)) EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  const ToolRun c = run_codegen("generate --check -o '" + out_.string() + "' '" + spec_.string() + "'", dir_ / "log.txt");
  EXPECT_EQ(c.status, 0) << c.output;
  // Regenerating gives the same bytes.
  const auto gen1 = snapshot(out_);
  ASSERT_EQ(run_codegen("generate -o '" + out_.string() + "' '" + spec_.string() + "'", dir_ / "log.txt").status, 0);
  EXPECT_EQ(snapshot(out_), gen1);
  // An edited generated file fails --check, naming it.
  spit(gen_ / "m.cpp", slurp(gen_ / "m.cpp") + "// edited\n");
  const ToolRun d = run_codegen("generate --check -o '" + out_.string() + "' '" + spec_.string() + "'", dir_ / "log.txt");
  EXPECT_NE(d.status, 0);
  EXPECT_NE(d.output.find((gen_ / "m.cpp").string() + ": differs"), std::string::npos) << d.output;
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
  s[9] = '#';  // the first byte after the header's opening brace
  spit(weights_, s);
  expect_rejected(weights_, "", "not valid JSON");
}

TEST_F(Malformed, HeaderWithAByteOrderMark) {
  std::string s = slurp(weights_);
  std::uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | static_cast<unsigned char>(s[static_cast<std::size_t>(i)]);
  n += 3;
  for (int i = 0; i < 8; ++i) s[static_cast<std::size_t>(i)] = static_cast<char>((n >> (8 * i)) & 0xff);
  s.insert(8, "\xef\xbb\xbf");
  spit(weights_, s);
  expect_rejected(weights_, "", "header must start with '{', not '\\xef' (a UTF-8 byte order mark)");
}

TEST_F(Malformed, DuplicateTensorInTheHeader) {
  // The writer's header holds each tensor once; repeat the first entry word for word.
  std::string s = slurp(weights_);
  const auto begin = s.find("\"actor.0.bias\""), end = s.find('}', begin) + 1;
  ASSERT_NE(begin, std::string::npos);
  const std::string entry = s.substr(begin, end - begin);  // "actor.0.bias":{...}
  s.insert(end, "," + entry);
  std::uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | static_cast<unsigned char>(s[static_cast<std::size_t>(i)]);
  n += entry.size() + 1;
  for (int i = 0; i < 8; ++i) s[static_cast<std::size_t>(i)] = static_cast<char>((n >> (8 * i)) & 0xff);
  spit(weights_, s);
  expect_rejected(weights_, "", "header: duplicate key 'actor.0.bias'");
}

TEST_F(Malformed, DuplicateKeyInTheSpec) {
  // "name" twice: the last would name the output files.
  edit_spec("\"name\":", "\"name\": \"other\", \"name\":");
  expect_rejected(spec_, "", "duplicate key 'name'");
  EXPECT_FALSE(fs::exists(out_ / "other.hpp"));
}

TEST_F(Malformed, DuplicateKeyInANestedSpecObject) {
  edit_spec("\"index\": 0", "\"index\": 0, \"index\": 2");
  expect_rejected(spec_, "", "duplicate key 'index'");
}

TEST_F(Malformed, OutputScaleThatOverflowsFloat) {
  // 3e38 is within float range itself, but net * 3e38 is not for |net| > 1.13.
  edit_spec("\"scale\": 1.0", "\"scale\": 3e38");
  expect_rejected(spec_, "", "field 'output.scale' / 'output.offset': output 0 = net * 3e+38 + 0 overflows float");
  edit_spec("\"offset\": 0.0", "\"offset\": 3e38");
  edit_spec("\"scale\": 3e38", "\"scale\": 1e38");
  expect_rejected(spec_, "", "output 0 = net * 1e+38 + 3e+38 overflows float");
  edit_spec("\"scale\": 1e38", "\"scale\": Infinity");
  expect_rejected(spec_, "", "not valid JSON");
}

// A file claiming a 2 GB header, backed by a 2 GB (sparse) file, is refused from its first 8
// bytes: fast and without reading the rest.
TEST_F(Malformed, HugeHeaderClaimIsRefusedBeforeReading) {
  const std::uint64_t size = 2ull << 30;
  {
    std::string len(8, '\0');
    const std::uint64_t n = size - 8;
    for (int i = 0; i < 8; ++i) len[static_cast<std::size_t>(i)] = static_cast<char>((n >> (8 * i)) & 0xff);
    spit(weights_, len + "{");
  }
  fs::resize_file(weights_, size);  // sparse: no disk blocks for the rest
  const auto t0 = std::chrono::steady_clock::now();
  // /usr/bin/time -f %M: the tool's max resident set size in KB, on the last line of the log.
  const bool have_time = fs::exists("/usr/bin/time");
  const ToolRun r = run_codegen("generate -o '" + out_.string() + "' '" + spec_.string() + "'", dir_ / "log.txt");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("exceeds the 104857600-byte cap"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_LT(seconds, 1.0);
  EXPECT_EQ(snapshot(out_), before_);
  if (have_time) {
    const std::string cmd = "/usr/bin/time -f '%M' '" + std::string(QUADFX_CODEGEN_EXE) + "' generate -o '" + out_.string() + "' '" +
                            spec_.string() + "' > /dev/null 2> '" + (dir_ / "rss.txt").string() + "'";
    ASSERT_NE(std::system(cmd.c_str()), 0);
    const std::string log = slurp(dir_ / "rss.txt");
    const auto last = log.find_last_of('\n', log.size() - 2);
    const long rss_kb = std::stol(log.substr(last == std::string::npos ? 0 : last + 1));
    std::printf("huge header claim: refused in %.3f s, max RSS %ld KB\n", seconds, rss_kb);
    EXPECT_LT(rss_kb, 64 * 1024);
  }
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

// ---- hostile inputs found by fuzzing: each fails at its root with one message ----

TEST_F(Malformed, F64WeightBeyondFloatRangeIsRefusedNotAHang) {
  auto w = weights();
  w["actor.0.weight"].dtype = qc::DType::F64;
  w["actor.0.weight"].values[0] = 1e308;  // made make_requant loop forever on an infinite factor
  qc::write_safetensors(weights_.string(), w);
  expect_rejected(weights_, "actor.0.weight", "element 0 (1e+308) is beyond float range (|v| <= 3.4e38)");
}

TEST_F(Malformed, WeightsTooLargeForTheFormatsAreRefusedNotClamped) {
  auto w = weights();
  w["actor.0.weight"].values[0] = 1e30;  // a float, but the requantisation factor exceeds 2^30
  qc::write_safetensors(weights_.string(), w);
  expect_rejected(weights_, "actor.0.weight", "row 0: requantisation factor");
}

TEST_F(Malformed, EmptyLayerIsRefusedNotACrash) {
  auto w = weights();
  w["actor.0.weight"].shape = {0, 5};  // SIGSEGV in packing_asserts before
  w["actor.0.weight"].values.clear();
  w["actor.0.bias"].shape = {0};
  w["actor.0.bias"].values.clear();
  qc::write_safetensors(weights_.string(), w);
  expect_rejected(weights_, "actor.0.weight", "shape [0, 5]: a layer needs 1 to 65536 output rows");
}

TEST_F(Malformed, MeanBeyondFloatRangeIsRefusedNotInff) {
  auto w = weights();
  w["obs_mean"].dtype = qc::DType::F64;
  w["obs_mean"].values[2] = -1e39;
  qc::write_safetensors(weights_.string(), w);
  expect_rejected(weights_, "obs_mean", "element 2 (-1e+39) is beyond float range");
}

TEST_F(Malformed, StdWhoseInverseOverflowsFloatIsRefused) {
  auto w = weights();
  w["obs_std"].dtype = qc::DType::F64;
  w["obs_std"].values[1] = 1e-39;
  qc::write_safetensors(weights_.string(), w);
  expect_rejected(weights_, "obs_std", "element 1 = 1e-39 must be > 0 with 1/std within float range");
}

TEST_F(Malformed, OutputScaleBeyondFloatRangeIsRefused) {
  edit_spec("\"scale\": 1.0", "\"scale\": 1e39");
  expect_rejected(spec_, "", "field 'output.scale' holds 1e+39, beyond float range");
}

TEST_F(Malformed, CalibrationBeyondFloatRangeIsRefused) {
  qc::Tensor x;
  x.dtype = qc::DType::F64;
  x.shape = {2, 5};
  x.values.assign(10, 0.5);
  x.values[7] = 4e38;
  qc::write_safetensors(calib_.string(), {{"inputs", x}});
  expect_rejected(calib_, "inputs", "element 7 (4e+38) is beyond float range");
}

TEST_F(Malformed, JsonNumberOverflowNamesTheFile) {
  const std::string good_spec = slurp(spec_);
  edit_spec("\"headroom\": 1.25", "\"headroom\": 1e999");  // nlohmann out_of_range escaped bare before
  expect_rejected(spec_, "", "not valid JSON: [json.exception.out_of_range.406] number overflow parsing '1e999'");
  spit(spec_, good_spec);
  const fs::path table = dir_ / "t.json";
  spit(table, R"({"name": "t", "friction_axis": [0, 1e999], "speed_axis_mps": [0, 1], "com_height_offset_m": [[0, 0], [0, 0]]})");
  expect_rejected(table, "", "not valid JSON", "'" + table.string() + "'");
  spit(weights_, raw_safetensors(R"({"a": {"dtype": "F32", "shape": [1e999], "data_offsets": [0, 4]}})", "abcd"));
  expect_rejected(weights_, "", "header is not valid JSON");
}

TEST_F(Malformed, DirectoryAsWeightsPath) {
  fs::create_directories(dir_ / "wdir");
  edit_spec("\"m.safetensors\"", "\"wdir\"");
  expect_rejected(dir_ / "wdir", "", "is a directory, not a file");
}

TEST_F(Malformed, AbsurdShapeIsRefused) {
  spit(weights_, raw_safetensors(R"({"a": {"dtype": "F32", "shape": [0, 9223372036854775808], "data_offsets": [0, 0]}})", ""));
  expect_rejected(weights_, "a", "shape dimension 9223372036854775808 exceeds 2147483647");
  edit_spec("\"input_size\": 5", "\"input_size\": 18446744073709551615");
  expect_rejected(spec_, "", "field 'input_size' = 18446744073709551615 out of range [1, 65536]");
}

TEST_F(Malformed, TableNameEscapingTheOutputFolderIsRefused) {
  const fs::path table = dir_ / "t.json";
  const std::string body = R"(, "friction_axis": [0, 1], "speed_axis_mps": [0, 1], "com_height_offset_m": [[0, 0], [0, -0.1]]})";
  spit(table, R"({"name": "../escaped_table")" + body);
  expect_rejected(table, "", "field 'name' = '../escaped_table' must be a C++ identifier", "'" + table.string() + "'");
  EXPECT_FALSE(fs::exists(dir_ / "escaped_table.hpp"));
  spit(table, R"({"name": "")" + body);
  expect_rejected(table, "", "field 'name' = '' must be a C++ identifier", "'" + table.string() + "'");
  spit(table, R"({"name": "namespace")" + body);
  expect_rejected(table, "", "must be a C++ identifier", "'" + table.string() + "'");
}

TEST_F(Malformed, SpecNameMustBeAnIdentifier) {
  edit_spec("\"name\": \"m\"", "\"name\": \"a__b\"");
  expect_rejected(spec_, "", "field 'name' = 'a__b' must be a C++ identifier");
}

TEST_F(Malformed, NewlinesInCommentsAndTensorNamesCannotInjectCode) {
  const fs::path table = dir_ / "t.json";
  spit(table, R"({"name": "t", "comment": "note\n#error injected", "friction_axis": [0, 1], "speed_axis_mps": [0, 1],)"
              R"( "com_height_offset_m": [[0, 0], [0, -0.1]]})");
  auto w = weights();
  const std::string evil = "actor.0.weight\n#error injected\\";
  w[evil] = w["actor.0.weight"];
  w.erase("actor.0.weight");
  qc::write_safetensors(weights_.string(), w);
  edit_spec("\"index\": 0", "\"weight\": \"actor.0.weight\\n#error injected\\\\\", \"bias\": \"actor.0.bias\"");
  expect_generated("'" + spec_.string() + "' '" + table.string() + "'");
  for (const char* f : {"t.hpp", "m.hpp", "m.cpp", "m.golden.hpp"}) {
    const std::string text = slurp(gen_ / f);
    EXPECT_EQ(text.find("\n#error injected"), std::string::npos) << f;
    EXPECT_EQ(text.find("\\\n"), std::string::npos) << f << ": a comment ending in a backslash continues onto the next line";
  }
  EXPECT_NE(slurp(gen_ / "t.hpp").find("// Table note: note\\x0a#error injected"), std::string::npos);
  EXPECT_NE(slurp(gen_ / "m.cpp").find("actor.0.weight\\x0a#error injected\\x5c"), std::string::npos);
}

TEST_F(Malformed, FailedLaterWriteLeavesNoPartialOutput) {
  fs::create_directories(out_ / "m.report.json");  // the 4th output cannot be replaced
  before_ = snapshot(out_);
  expect_rejected(out_ / "m.report.json", "", "exists and is not a regular file; nothing was written");
  for (const auto& e : fs::recursive_directory_iterator(out_)) EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

TEST_F(Malformed, SubnormalWeightRowIsQuantisedAsZerosNotNaN) {
  auto w = weights();
  auto& t = w["actor.0.weight"];
  t.dtype = qc::DType::F64;
  for (int c = 0; c < 5; ++c) t.values[static_cast<std::size_t>(2 * 5 + c)] = (c % 2 ? -1 : 1) * 1e-310;
  qc::write_safetensors(weights_.string(), w);
  expect_generated();
  EXPECT_NE(slurp(out_ / "m.report.md").find("Worst output"), std::string::npos);
}

TEST_F(Malformed, TwoSpecsWithTheSameNameAreRefused) {
  fs::create_directories(dir_ / "other");
  for (const char* f : {"m.safetensors", "m.calib.safetensors", "m.spec.json"}) fs::copy_file(dir_ / f, dir_ / "other" / f);
  expect_rejected(dir_ / "other" / "m.spec.json", "", "two inputs with the same name into one folder",
                  "'" + spec_.string() + "' '" + (dir_ / "other" / "m.spec.json").string() + "'");
}

// ---- what a PyTorch user's files look like ----

TEST_F(Malformed, UnusedTensorIsAnErrorUnderStrict) {
  auto w = weights();
  w["actor.4.weight"] = w["actor.2.weight"];  // a layer the spec leaves out
  qc::write_safetensors(weights_.string(), w);
  expect_rejected(weights_, "actor.4.weight", "not used by the spec " + spec_.string() +
                                                   " (unused: actor.4.weight); add the layer to the spec, or pass --no-strict");
  const std::string log = expect_generated("--no-strict '" + spec_.string() + "'");
  EXPECT_NE(slurp(out_ / "m.report.md").find("unused tensors of the weights file: `actor.4.weight`"), std::string::npos);
  edit_spec("\"input_size\"", "\"ignore_tensors\": [\"actor.4.*\"], \"input_size\"");
  expect_generated();
  EXPECT_NE(slurp(out_ / "m.report.md").find("ignored on purpose: `actor.4.weight`"), std::string::npos);
  edit_spec("\"actor.4.*\"", "\"critic.*\"");
  expect_rejected(spec_, "", "field 'ignore_tensors' names 'critic.*', which matches no tensor of");
}

TEST_F(Malformed, KindIsReadFromTheContentNotTheName) {
  const fs::path renamed = dir_ / "policy_model.json";  // not *.spec.json
  fs::copy_file(spec_, renamed);
  expect_generated("'" + renamed.string() + "'");
  EXPECT_TRUE(fs::exists(out_ / "m.report.json"));
  const fs::path table = dir_ / "table.spec.json";  // a table named like a spec
  spit(table, R"({"name": "t", "friction_axis": [0, 1], "speed_axis_mps": [0, 1], "com_height_offset_m": [[0, 0], [0, -0.1]]})");
  expect_generated("'" + table.string() + "'");
  EXPECT_TRUE(fs::exists(gen_ / "t.hpp"));
  const fs::path neither = dir_ / "x.json";
  spit(neither, R"({"name": "x"})");
  expect_rejected(neither, "", "neither a model spec (field 'weights') nor a decision table", "'" + neither.string() + "'");
  expect_rejected(neither, "", "missing field 'weights'", "--kind spec '" + neither.string() + "'");
}

TEST_F(Malformed, BiasNullMeansNoBiasAndAnEmptyNameIsRefused) {
  edit_spec("\"index\": 2", "\"index\": 2, \"bias\": null");
  expect_rejected(weights_, "actor.2.bias", "not used by the spec");  // the file still has it
  auto w = weights();
  w.erase("actor.2.bias");
  qc::write_safetensors(weights_.string(), w);
  expect_generated();
  EXPECT_NE(slurp(gen_ / "m.cpp").find("no bias (zeros)"), std::string::npos);
  edit_spec("\"bias\": null", "\"bias\": \"\"");
  expect_rejected(spec_, "", "write \"bias\": null for a layer without bias");
}

TEST_F(Malformed, HalfPrecisionWeightsAreReadAndReported) {
  auto w = weights();
  for (auto& kv : w) kv.second.dtype = kv.first.find("weight") != std::string::npos ? qc::DType::BF16 : qc::DType::F16;
  qc::write_safetensors(weights_.string(), w);
  expect_generated();
  EXPECT_NE(slurp(out_ / "m.report.md").find("weights file dtypes: 2 x BF16, 4 x F16 (converted exactly"), std::string::npos)
      << slurp(out_ / "m.report.md");
}

// Names and strings from an input reach the message quoted, with a newline and terminal escape
// sequences escaped (\x0a, \x1b): one line that cannot fake a log line or hide text.
TEST_F(Malformed, HostileStringsAreQuotedAndEscapedOnOneLine) {
  const auto no_raw_control = [](const std::string& out) {
    for (std::size_t i = 0; i + 1 < out.size(); ++i)
      EXPECT_FALSE(static_cast<unsigned char>(out[i]) < 0x20 || out[i] == '\x7f') << "raw byte " << int(out[i]) << " at " << i << ": " << out;
  };
  // A tensor name (an extra tensor, refused by --strict).
  auto w = weights();
  w["evil\nquadfx-codegen: error: fake\x1b[2J"] = w["actor.0.bias"];
  qc::write_safetensors(weights_.string(), w);
  std::string out = expect_rejected(weights_, "", "tensor 'evil\\x0aquadfx-codegen: error: fake\\x1b[2J'");
  no_raw_control(out);
  // A spec field name (unknown field).
  const std::string good_spec = slurp(spec_);
  edit_spec("\"name\":", "\"bad\\nfield\\u001b[0m\": 1, \"name\":");
  w.erase("evil\nquadfx-codegen: error: fake\x1b[2J");
  qc::write_safetensors(weights_.string(), w);
  out = expect_rejected(spec_, "", "unknown field 'bad\\x0afield\\x1b[0m'");
  no_raw_control(out);
  spit(spec_, good_spec);
  // A dtype string.
  std::string s = slurp(weights_);
  const auto pos = s.find("\"F32\"");
  ASSERT_NE(pos, std::string::npos);
  s.replace(pos, 5, "\"F\\n3\\u001b\"");  // 7 bytes longer: the header length is rewritten below
  const std::uint64_t old_len = static_cast<unsigned char>(s[0]) | (static_cast<std::uint64_t>(static_cast<unsigned char>(s[1])) << 8);
  const std::uint64_t new_len = old_len + 7;
  s[0] = static_cast<char>(new_len & 0xff);
  s[1] = static_cast<char>((new_len >> 8) & 0xff);
  spit(weights_, s);
  out = expect_rejected(weights_, "actor.0.bias", "unsupported dtype 'F\\x0a3\\x1b'");
  no_raw_control(out);
  // A file name given on the command line (a JSON object that is neither a spec nor a table).
  const fs::path odd = dir_ / "odd\nname\x1b[1m.spec.json";
  spit(odd, "{}");
  const ToolRun r = run_codegen("generate -o '" + out_.string() + "' '" + odd.string() + "'", dir_ / "log.txt");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("odd\\x0aname\\x1b[1m.spec.json"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  no_raw_control(r.output);
}

// Several inputs: all are generated and checked first, then every output goes through a
// temporary file; when the second input's output folder cannot be made, the first input's
// (new, empty) folders are removed again and nothing new remains anywhere.
TEST_F(Malformed, SeveralInputsAllOrNothingIncludingNewFolders) {
  fs::create_directories(dir_ / "b");
  qc::ExampleOptions o;
  o.name = "b";
  o.kind = "mlp";
  o.sizes = {3, 2};
  o.calib_samples = 8;
  qc::write_example(o, (dir_ / "b").string());
  spit(dir_ / "b" / "generated", "a file where the output folder would go\n");
  const auto tree_before = [&] {
    std::vector<std::string> names;
    for (const auto& e : fs::recursive_directory_iterator(dir_)) names.push_back(e.path().string());
    std::sort(names.begin(), names.end());
    return names;
  };
  const auto before = tree_before();
  // Default output folders: <dir>/generated (new) for m, <dir>/b/generated (a file) for b.
  const ToolRun r = run_codegen("generate '" + spec_.string() + "' '" + (dir_ / "b" / "b.spec.json").string() + "'", dir_ / "log.txt");
  fs::remove(dir_ / "log.txt");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find((dir_ / "b" / "generated").string()), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "generated")) << "the first input's new output folder was left behind";
  EXPECT_EQ(tree_before(), before);
}

// The spec's comment is one banner line of every generated C++ file, escaped.
TEST_F(Malformed, CommentGoesIntoTheBannerOnOneEscapedLine) {
  edit_spec("\"comment\": \"seeded example policy (random weights, seed 1), not a trained network\"",
            "\"comment\": \"trained 1500 iterations\\n#error injected\\u001b[2J\"");
  expect_generated();
  for (const char* f : {"m.hpp", "m.cpp", "m.golden.hpp"}) {
    const std::string text = slurp(gen_ / f);
    EXPECT_NE(text.find("\n// comment: trained 1500 iterations\\x0a#error injected\\x1b[2J\n"), std::string::npos) << f;
    EXPECT_EQ(text.find("\n#error injected"), std::string::npos) << f;
  }
  // Without a comment there is no comment line.
  std::string s = slurp(spec_);
  const auto at = s.find("  \"comment\":");
  s.erase(at, s.find('\n', at) + 1 - at);
  spit(spec_, s);
  expect_generated();
  EXPECT_EQ(slurp(gen_ / "m.hpp").find("// comment:"), std::string::npos);
}

// A bias beyond 2^62 at its accumulator scale (weights 1e-25 against a bias of 0.5, Q-format
// input): the row's weight scale is coarsened until the bias fits, and the output is the bias.
TEST_F(Malformed, BiasBeyondTheInt64LimitCoarsensItsRow) {
  auto w = weights();
  for (int c = 0; c < 4; ++c) w["actor.2.weight"].values[static_cast<std::size_t>(c)] = (c % 2 ? -1e-25 : 1e-25);
  w["actor.2.bias"].values[0] = 0.5;
  qc::write_safetensors(weights_.string(), w);
  const std::string out = expect_generated();
  const std::string report = slurp(out_ / "m.report.json");
  const auto at = report.find("\"max_abs\"");
  ASSERT_NE(at, std::string::npos) << out;
  const double err0 = std::stod(report.substr(report.find('[', at) + 1));
  EXPECT_LT(err0, 1e-4) << report.substr(at, 80);
}
