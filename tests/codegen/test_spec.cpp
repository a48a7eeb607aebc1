// Model spec parsing and resolution against weights.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "quadfx/codegen/error.hpp"
#include "quadfx/codegen/float_model.hpp"
#include "quadfx/codegen/quantize.hpp"
#include "quadfx/codegen/spec.hpp"

namespace qc = quadfx::codegen;

namespace {

qc::Tensor filled(std::vector<std::int64_t> shape, double v) {
  qc::Tensor t;
  t.shape = std::move(shape);
  t.values.assign(static_cast<std::size_t>(t.numel()), v);
  return t;
}

std::string spec_error(const std::string& text) {
  try {
    qc::parse_spec_text(text, "m.spec.json");
  } catch (const qc::Error& e) {
    return e.what();
  }
  return "";
}

std::string resolve_error(const qc::ModelSpec& s, const qc::TensorFile& w) {
  try {
    qc::resolve_model(s, w);
  } catch (const qc::Error& e) {
    return e.what();
  }
  return "resolved without an error";
}

const char* kMlp = R"({
  "name": "pol", "weights": "pol.safetensors", "calibration": "calib/pol.calib.safetensors",
  "input_size": 3, "weight_bits": 8, "headroom": 1.5,
  "input": {"mean": "obs_mean", "std": [2.0], "clip": 4},
  "mlp": {"prefix": "actor", "layers": [
    {"index": 0, "activation": "elu"},
    {"index": 2, "activation": "tanh", "weight_bits": 16, "out": 2}]},
  "output": {"scale": [0.5, 2.0], "offset": 1}
})";

}  // namespace

TEST(Spec, ParsesAnMlpWithPytorchNamesAndOverrides) {
  const auto s = qc::parse_spec_text(kMlp, "dir/pol.spec.json");
  EXPECT_EQ(s.name, "pol");
  EXPECT_EQ(s.weights_path(), "dir/pol.safetensors");
  EXPECT_EQ(s.calibration_path(), "dir/calib/pol.calib.safetensors");
  EXPECT_EQ(s.input_size, 3);
  EXPECT_EQ(s.weight_bits, 8);
  EXPECT_DOUBLE_EQ(s.headroom, 1.5);
  EXPECT_EQ(s.input_mean.tensor, "obs_mean");
  EXPECT_EQ(s.input_std.values, std::vector<double>{2.0});
  EXPECT_DOUBLE_EQ(s.input_clip, 4.0);
  ASSERT_EQ(s.mlp.size(), 2u);
  EXPECT_EQ(s.mlp[0].weight, "actor.0.weight");
  EXPECT_EQ(s.mlp[1].bias, "actor.2.bias");
  EXPECT_EQ(s.mlp[0].activation, qc::Activation::Elu);
  EXPECT_EQ(s.mlp[1].activation, qc::Activation::Tanh);
  EXPECT_EQ(s.mlp[0].weight_bits, 0);
  EXPECT_EQ(s.mlp[1].weight_bits, 16);
  EXPECT_FALSE(s.lstm.has_value());
}

TEST(Spec, ResolvesWeightsChainsSizesAndAppliesPerLayerBits) {
  const auto s = qc::parse_spec_text(kMlp, "pol.spec.json");
  qc::TensorFile w;
  w.path = "pol.safetensors";
  w.tensors["obs_mean"] = filled({3}, 0.25);
  w.tensors["actor.0.weight"] = filled({4, 3}, 0.1);
  w.tensors["actor.0.bias"] = filled({4}, 0.0);
  w.tensors["actor.2.weight"] = filled({2, 4}, 0.2);
  w.tensors["actor.2.bias"] = filled({2}, 0.0);
  const auto m = qc::resolve_model(s, w);
  EXPECT_EQ(m.output_size(), 2);
  EXPECT_EQ(m.dense[0].weight_bits, 8);
  EXPECT_EQ(m.dense[1].weight_bits, 16);
  EXPECT_EQ(m.input_mean, (std::vector<double>{0.25, 0.25, 0.25}));
  EXPECT_EQ(m.input_std, (std::vector<double>{2.0, 2.0, 2.0}));
  EXPECT_EQ(m.output_scale, (std::vector<double>{0.5, 2.0}));
  EXPECT_EQ(m.output_offset, (std::vector<double>{1.0, 1.0}));
  // Float model: x = clip((1 - 0.25) / 2) = 0.375; h = elu(0.1 * 3 * 0.375); y = tanh(0.8 h).
  qc::FloatModel fm(m);
  const double raw[3] = {1.0, 1.0, 1.0};
  double out[2];
  fm.forward(raw, nullptr, out);
  const double h = 0.1125;
  EXPECT_NEAR(out[0], std::tanh(0.8 * h) * 0.5 + 1.0, 1e-12);
  EXPECT_NEAR(out[1], std::tanh(0.8 * h) * 2.0 + 1.0, 1e-12);

  w.tensors["actor.2.weight"] = filled({3, 4}, 0.2);
  try {
    qc::resolve_model(s, w);
    FAIL();
  } catch (const qc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("tensor 'actor.2.weight'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("out = 2"), std::string::npos) << e.what();
  }
  w.tensors["actor.2.weight"] = filled({2, 5}, 0.2);
  try {
    qc::resolve_model(s, w);
    FAIL();
  } catch (const qc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not chain"), std::string::npos) << e.what();
  }
}

TEST(Spec, ResolvesAnLstmWithEmptyPrefixAndSumsTheBiases) {
  const auto s = qc::parse_spec_text(R"({"name": "est", "weights": "w", "input_size": 2, "lstm": {"hidden_size": 3}})", "e.spec.json");
  qc::TensorFile w;
  w.path = "w";
  w.tensors["weight_ih_l0"] = filled({12, 2}, 0.1);
  w.tensors["weight_hh_l0"] = filled({12, 3}, 0.1);
  w.tensors["bias_ih_l0"] = filled({12}, 0.25);
  w.tensors["bias_hh_l0"] = filled({12}, 0.5);
  const auto m = qc::resolve_model(s, w);
  ASSERT_EQ(m.lstm.size(), 1u);
  EXPECT_EQ(m.lstm[0].hidden, 3);
  EXPECT_EQ(m.output_size(), 3);
  EXPECT_DOUBLE_EQ(m.lstm[0].b[7], 0.75);
  w.tensors["weight_hh_l0"] = filled({12, 4}, 0.1);
  EXPECT_THROW(qc::resolve_model(s, w), qc::Error);
}

TEST(Spec, RejectsBadSpecsNamingTheField) {
  EXPECT_NE(spec_error("{").find("not valid JSON"), std::string::npos);
  EXPECT_NE(spec_error(R"({"name": "a", "weights": "w", "input_size": 3, "mlp": {"layers": [{"index": 0}]}, "colour": 1})")
                .find("unknown field 'colour'"),
            std::string::npos);
  EXPECT_NE(spec_error(R"({"name": "a", "weights": "w", "input_size": 3, "weight_bits": 12, "mlp": {"layers": [{"index": 0}]}})")
                .find("must be 8 or 16"),
            std::string::npos);
  EXPECT_NE(spec_error(R"({"name": "a", "weights": "w", "input_size": 3, "mlp": {"layers": [{"index": 0, "activation": "gelu"}]}})")
                .find("mlp.layers[0].activation"),
            std::string::npos);
  EXPECT_NE(spec_error(R"({"name": "a-b", "weights": "w", "input_size": 3, "lstm": {}})").find("C++ identifier"), std::string::npos);
  EXPECT_NE(spec_error(R"({"name": "a", "weights": "w", "input_size": 3})").find("'lstm' stage, an 'mlp' stage"), std::string::npos);
  EXPECT_NE(spec_error(R"({"name": "a", "input_size": 3, "lstm": {}})").find("missing field 'weights'"), std::string::npos);
  EXPECT_NE(spec_error(R"({"name": "a", "weights": "w", "input_size": 3, "mlp": {"layers": [{"activation": "elu"}]}})")
                .find("mlp.layers[0].weight"),
            std::string::npos);
}

TEST(Spec, StackedLstmReadsEveryLayerAndRefusesLeftOverLayers) {
  const char* text = R"({"name": "est", "weights": "w", "input_size": 2, "lstm": {"prefix": "lstm", "num_layers": 2}})";
  const auto s = qc::parse_spec_text(text, "e.spec.json");
  qc::TensorFile w;
  w.path = "w";
  for (int k = 0; k < 3; ++k) {
    const std::string sfx = "_l" + std::to_string(k);
    w.tensors["lstm.weight_ih" + sfx] = filled({12, k == 0 ? 2 : 3}, 0.1);
    w.tensors["lstm.weight_hh" + sfx] = filled({12, 3}, 0.1);
    w.tensors["lstm.bias_ih" + sfx] = filled({12}, 0.25);
    w.tensors["lstm.bias_hh" + sfx] = filled({12}, 0.5);
  }
  try {  // the file has 3 layers, the spec 2: not silently a smaller model
    qc::resolve_model(s, w);
    FAIL();
  } catch (const qc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("w: tensor 'lstm.weight_ih_l2': the file has more LSTM layers than the spec's lstm.num_layers = 2"),
              std::string::npos)
        << e.what();
  }
  for (const char* n : {"lstm.weight_ih_l2", "lstm.weight_hh_l2", "lstm.bias_ih_l2", "lstm.bias_hh_l2"}) w.tensors.erase(n);
  const auto m = qc::resolve_model(s, w);
  ASSERT_EQ(m.lstm.size(), 2u);
  EXPECT_EQ(m.lstm[1].in, 3);
  EXPECT_EQ(m.lstm[1].layer, 1);
  EXPECT_TRUE(m.unused_tensors.empty());
  EXPECT_EQ(m.used_tensors.size(), 8u);
  EXPECT_EQ(m.dtypes.at("F32"), 8);
}

TEST(Spec, RecurrentLayersWithoutBias) {
  for (const auto& [cell, gates] : {std::pair<std::string, int>{"lstm", 4}, std::pair<std::string, int>{"gru", 3}}) {
    const auto s = qc::parse_spec_text(R"({"name": "e", "weights": "w", "input_size": 2, ")" + cell + R"(": {"bias": null}})", "e.spec.json");
    qc::TensorFile w;
    w.path = "w";
    w.tensors["weight_ih_l0"] = filled({3 * gates, 2}, 0.1);
    w.tensors["weight_hh_l0"] = filled({3 * gates, 3}, 0.1);
    const auto m = qc::resolve_model(s, w);
    EXPECT_FALSE(m.lstm[0].has_bias);
    EXPECT_EQ(m.lstm[0].b, std::vector<double>(3 * gates, 0.0));
    EXPECT_EQ(m.lstm[0].b_hh, std::vector<double>(cell == "gru" ? 9 : 0, 0.0)) << cell;
    w.tensors["bias_hh_l0"] = filled({3 * gates}, 0.25);  // a bias the spec says is absent
    EXPECT_NE(resolve_error(s, w).find("tensor 'bias_hh_l0': present but the spec says " + cell + ".bias = null"), std::string::npos)
        << resolve_error(s, w);
    EXPECT_NE(spec_error(R"({"name": "e", "weights": "w", "input_size": 2, ")" + cell + R"(": {"bias": "b"}})")
                  .find("'" + cell + ".bias' must be null or false"),
              std::string::npos);
  }
}

TEST(Spec, RecurrentCalibrationMustBeSequences) {
  qc::Tensor rows = filled({10, 4}, 0.5);
  try {
    qc::calibration_from_tensor(rows, "c.safetensors", 4, true);
    FAIL();
  } catch (const qc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("c.safetensors: tensor 'inputs': shape [10, 4]: a recurrent model needs sequences"), std::string::npos)
        << e.what();
  }
  const auto mlp = qc::calibration_from_tensor(filled({3, 5, 4}, 0.5), "c", 4, false);
  EXPECT_EQ(mlp.sequences.size(), 15u);  // independent rows for an MLP
  const auto rnn = qc::calibration_from_tensor(filled({3, 5, 4}, 0.5), "c", 4, true);
  EXPECT_EQ(rnn.sequences.size(), 3u);
  EXPECT_EQ(rnn.samples(), 15u);
}

TEST(Spec, InputKindFromTheContent) {
  EXPECT_EQ(qc::detect_input_kind(R"({"weights": "w"})", "a.json"), qc::InputKind::ModelSpec);
  EXPECT_EQ(qc::detect_input_kind(R"({"com_height_offset_m": []})", "a.spec.json"), qc::InputKind::DecisionTable);
  EXPECT_THROW(qc::detect_input_kind("[1]", "a.json"), qc::Error);
}

TEST(Spec, GruKeepsBhnOnTheRecurrentSideAndStacks) {
  const auto s = qc::parse_spec_text(R"({"name": "g", "weights": "w", "input_size": 2, "gru": {"prefix": "gru", "num_layers": 2}})",
                                     "g.spec.json");
  ASSERT_TRUE(s.lstm.has_value());
  EXPECT_EQ(s.lstm->cell, qc::Cell::Gru);
  qc::TensorFile w;
  w.path = "w";
  for (int k = 0; k < 2; ++k) {
    const std::string sfx = "_l" + std::to_string(k);
    w.tensors["gru.weight_ih" + sfx] = filled({9, k == 0 ? 2 : 3}, 0.1);  // 3H rows, H = 3
    w.tensors["gru.weight_hh" + sfx] = filled({9, 3}, 0.1);
    w.tensors["gru.bias_ih" + sfx] = filled({9}, 0.25);
    w.tensors["gru.bias_hh" + sfx] = filled({9}, 0.5);
  }
  const auto m = qc::resolve_model(s, w);
  ASSERT_EQ(m.lstm.size(), 2u);
  EXPECT_EQ(m.lstm[0].cell, qc::Cell::Gru);
  EXPECT_EQ(m.lstm[0].hidden, 3);
  EXPECT_EQ(m.lstm[1].in, 3);
  EXPECT_EQ(m.output_size(), 3);
  // r, z rows (0..5): b_ih + b_hh folded on the input side; n rows (6..8): b_in there, b_hn apart.
  EXPECT_DOUBLE_EQ(m.lstm[0].b[0], 0.75);
  EXPECT_DOUBLE_EQ(m.lstm[0].b[5], 0.75);
  EXPECT_DOUBLE_EQ(m.lstm[0].b[6], 0.25);
  EXPECT_EQ(m.lstm[0].b_hh, (std::vector<double>{0, 0, 0, 0, 0, 0, 0.5, 0.5, 0.5}));
  EXPECT_TRUE(m.unused_tensors.empty());
  // An LSTM-shaped tensor (4H rows) read as a GRU with hidden_size 3 is refused by name.
  const auto s3 = qc::parse_spec_text(R"({"name": "g", "weights": "w", "input_size": 2, "gru": {"prefix": "gru", "hidden_size": 4, "num_layers": 2}})",
                                      "g.spec.json");
  EXPECT_NE(resolve_error(s3, w).find(
                "w: tensor 'gru.weight_ih_l0': shape [9, 2] does not match the spec's gru.hidden_size 4 (expected 12 rows)"),
            std::string::npos)
      << resolve_error(s3, w);
  const auto s1 = qc::parse_spec_text(R"({"name": "g", "weights": "w", "input_size": 2, "gru": {"prefix": "gru"}})", "g.spec.json");
  // layer _l1 left out of the spec:
  EXPECT_NE(resolve_error(s1, w).find(
                "tensor 'gru.weight_ih_l1': the file has more GRU layers than the spec's gru.num_layers = 1"),
            std::string::npos)
      << resolve_error(s1, w);
  w.tensors["gru.weight_ih_l0"] = filled({8, 2}, 0.1);  // not a multiple of 3
  EXPECT_NE(resolve_error(s, w).find(
                "shape [8, 2] must be [3*hidden, input]"),
            std::string::npos)
      << resolve_error(s, w);
}

TEST(Spec, OneRecurrentStageWithTheGruFields) {
  EXPECT_NE(spec_error(R"({"name": "g", "weights": "w", "input_size": 2, "gru": {}, "lstm": {}})").find("fields 'lstm' and 'gru' both given"),
            std::string::npos);
  EXPECT_NE(spec_error(R"({"name": "g", "weights": "w", "input_size": 2, "gru": {"cells": 2}})").find("unknown field 'gru.cells'"),
            std::string::npos);
}

// ------------------------------------------------------------------------------ spec writer
namespace {

std::string file_text(const std::string& path) {
  const auto bytes = qc::read_file_bytes(path);
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace

// The committed specs were written by the trainer and `quadfx-codegen example` through
// write_spec: reading one and writing it again gives the file byte for byte.
TEST(SpecWriter, CommittedSpecsRoundTripByteForByte) {
  int n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(QUADFX_WEIGHTS_DIR)) {
    const std::string path = e.path().string();
    if (path.size() < 10 || path.compare(path.size() - 10, 10, ".spec.json") != 0) continue;
    EXPECT_EQ(qc::spec_text(qc::parse_spec(path)), file_text(path)) << path;
    ++n;
  }
  EXPECT_GE(n, 8);  // policy, estimator, the two examples, Table 5's four policies
}

TEST(SpecWriter, EveryFieldSurvivesTheRoundTrip) {
  const char* text = R"({
    "name": "m", "comment": "two layers", "weights": "m.safetensors", "input_size": 4,
    "weight_bits": 8, "headroom": 2.0, "count_saturations": true, "ignore_tensors": ["extra"],
    "input": {"mean": [0.5, 1, 2, 3], "std": "s", "clip": 3},
    "gru": {"prefix": "rnn", "hidden_size": 8, "num_layers": 2, "weight_bits": 16, "bias": null},
    "mlp": {"prefix": "head", "layers": [
      {"index": 0, "activation": "relu", "bias": null},
      {"index": 2, "weight": "other.weight", "activation": "sigmoid", "out": 1},
      {"weight": "last.weight", "bias": "last.bias", "activation": "none", "weight_bits": 16}]},
    "output": {"scale": 0.25}
  })";
  const qc::ModelSpec a = qc::parse_spec_text(text, "m.spec.json");
  const std::string written = qc::spec_text(a);
  const qc::ModelSpec b = qc::parse_spec_text(written, "m.spec.json");
  EXPECT_EQ(qc::spec_text(b), written);
  EXPECT_EQ(b.comment, "two layers");
  EXPECT_TRUE(b.count_saturations);
  EXPECT_EQ(b.ignore_tensors, std::vector<std::string>{"extra"});
  EXPECT_EQ(b.input_mean.values, (std::vector<double>{0.5, 1, 2, 3}));
  EXPECT_EQ(b.input_std.tensor, "s");
  EXPECT_EQ(b.input_clip, 3.0);
  ASSERT_TRUE(b.lstm);
  EXPECT_EQ(b.lstm->cell, qc::Cell::Gru);
  EXPECT_EQ(b.lstm->num_layers, 2);
  EXPECT_EQ(b.lstm->hidden_size, 8);
  EXPECT_EQ(b.lstm->weight_bits, 16);
  EXPECT_FALSE(b.lstm->has_bias);
  ASSERT_EQ(b.mlp.size(), 3u);
  EXPECT_FALSE(b.mlp[0].has_bias);
  EXPECT_EQ(b.mlp[0].weight, "head.0.weight");
  EXPECT_EQ(b.mlp[1].weight, "other.weight");
  EXPECT_EQ(b.mlp[1].bias, "head.2.bias");
  EXPECT_EQ(b.mlp[1].activation, qc::Activation::Sigmoid);
  EXPECT_EQ(b.mlp[1].expect_out, 1);
  EXPECT_EQ(b.mlp[2].index, -1);
  EXPECT_EQ(b.mlp[2].bias, "last.bias");
  EXPECT_EQ(b.mlp[2].weight_bits, 16);
  EXPECT_EQ(b.output_scale.values, std::vector<double>{0.25});
  EXPECT_FALSE(b.output_offset.present());
}

TEST(SpecWriter, RefusesASpecCodegenWouldRefuse) {
  qc::ModelSpec s = qc::parse_spec_text(kMlp, "m.spec.json");
  s.name = "not an identifier";
  EXPECT_THROW(qc::spec_text(s), qc::Error);
  s = qc::parse_spec_text(kMlp, "m.spec.json");
  s.mlp.clear();
  EXPECT_THROW(qc::spec_text(s), qc::Error);
}
