// Malformed-input corpus: each bad input gives ONE clear message naming the file and the tensor,
// a non-zero exit status, and leaves the output folder exactly as it was (the values' cases:
// test_malformed_values.cpp).
#include "malformed_fixture.hpp"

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
