// quadfx-codegen on malformed values (numbers beyond float range, absurd shapes, hostile
// names and strings, partial writes): refused with one line naming the file, nothing written.
#include "malformed_fixture.hpp"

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
