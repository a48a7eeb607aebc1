// Model spec (JSON) and the model it resolves to once its weights are loaded.
//
// A model is an optional LSTM stage followed by an optional MLP stage (at least one):
//   policy    = MLP                      (input -> dense ... dense -> output)
//   estimator = LSTM + linear head       (input -> LSTM h -> dense -> output)
// Tensor names follow PyTorch: nn.Sequential "<prefix>.<i>.weight/.bias", nn.LSTM
// "<prefix>.weight_ih_l0" [4H, I], "weight_hh_l0" [4H, H], "bias_ih_l0", "bias_hh_l0" [4H]
// (gate order i, f, g, o). The format is documented with examples in codegen/README.md.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "quadfx/codegen/safetensors.hpp"

namespace quadfx::codegen {

enum class Activation { None, Elu, Tanh, Relu, Sigmoid };
const char* activation_name(Activation a) noexcept;

/// A vector given as a tensor name in the weights file, inline numbers, or one number.
struct VectorSource {
  std::string tensor;            // non-empty: read from the weights file
  std::vector<double> values;    // inline values (size 1 = broadcast)
  bool present() const noexcept { return !tensor.empty() || !values.empty(); }
};

struct DenseSpec {
  std::string weight;            // tensor [out, in]
  std::string bias;              // tensor [out]
  Activation activation = Activation::None;
  int weight_bits = 0;           // 0: the model's weight_bits
  int expect_out = 0;            // 0: any; else the weight's rows must match
};

struct LstmSpec {
  std::string prefix;            // "" or e.g. "lstm" (names become "lstm.weight_ih_l0")
  int hidden_size = 0;           // 0: from the tensors; else must match
  int weight_bits = 0;           // 0: the model's weight_bits
  std::string tensor(const std::string& base) const { return prefix.empty() ? base : prefix + "." + base; }
};

struct ModelSpec {
  std::string path;              // the spec file (for messages and relative paths)
  std::string name;              // C++ identifier: namespace quadfx::weights::<name>
  std::string weights;           // safetensors path, relative to the spec's folder
  std::string calibration;       // safetensors path, relative to the spec's folder
  int input_size = 0;
  int weight_bits = 16;          // 8 or 16
  double headroom = 1.25;        // activation format covers headroom x calibrated max |x|
  VectorSource input_mean, input_std;
  double input_clip = 0.0;       // 0: no clip; else normalised input clipped to +-clip
  std::optional<LstmSpec> lstm;
  std::vector<DenseSpec> mlp;
  VectorSource output_scale, output_offset;

  /// Paths resolved against the spec's folder.
  std::string weights_path() const;
  std::string calibration_path() const;
};

/// Parses a spec file; Error naming the file and the field on any problem.
ModelSpec parse_spec(const std::string& path);
ModelSpec parse_spec_text(const std::string& text, const std::string& path);

struct DenseWeights {
  int in = 0, out = 0;
  std::vector<double> w;          // [out][in] row-major
  std::vector<double> b;          // [out]
  Activation activation = Activation::None;
  int weight_bits = 16;
  std::string weight_name, bias_name;
};

struct LstmWeights {
  int in = 0, hidden = 0;
  std::vector<double> w_ih;       // [4H][in]
  std::vector<double> w_hh;       // [4H][H]
  std::vector<double> b;          // [4H] = bias_ih + bias_hh
  int weight_bits = 16;
  std::string prefix;
};

/// A spec with its tensors loaded, shapes checked and chained.
struct ResolvedModel {
  ModelSpec spec;
  std::string weights_path;
  std::optional<LstmWeights> lstm;
  std::vector<DenseWeights> dense;
  std::vector<double> input_mean, input_std;     // size input_size (identity: 0 / 1)
  std::vector<double> output_scale, output_offset;  // size output_size (identity: 1 / 0)

  int input_size() const noexcept { return spec.input_size; }
  int output_size() const noexcept;
};

/// Loads the tensors named by the spec from `weights` and checks them against the spec.
ResolvedModel resolve_model(const ModelSpec& spec, const TensorFile& weights);

}  // namespace quadfx::codegen
