// Model spec (JSON) and the model it resolves to once its weights are loaded.
//
// A model is an optional recurrent stage (stacked LSTM or GRU layers) followed by an optional MLP
// stage (at least one):
//   policy    = MLP                      (input -> dense ... dense -> output)
//   estimator = LSTM + linear head       (input -> LSTM h -> dense -> output)
// Tensor names follow PyTorch: nn.Sequential "<prefix>.<i>.weight/.bias", nn.LSTM
// "<prefix>.weight_ih_l<k>" [4H, I], "weight_hh_l<k>" [4H, H], "bias_ih_l<k>", "bias_hh_l<k>" [4H]
// (gate order i, f, g, o; k = 0 .. num_layers - 1), nn.GRU the same names with 3H rows (gate
// order r, z, n). The format is documented with examples in codegen/README.md.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "quadfx/codegen/safetensors.hpp"

namespace quadfx::codegen {

enum class Activation { None, Elu, Tanh, Relu, Sigmoid };
const char* activation_name(Activation a) noexcept;
/// "elu", "tanh", "relu", "sigmoid", "none" (also "linear", "identity"); nullopt otherwise.
std::optional<Activation> activation_from_name(const std::string& text) noexcept;

/// A vector given as a tensor name in the weights file, inline numbers, or one number.
struct VectorSource {
  std::string tensor;            // non-empty: read from the weights file
  std::vector<double> values;    // inline values (size 1 = broadcast)
  bool present() const noexcept { return !tensor.empty() || !values.empty(); }
};

struct DenseSpec {
  int index = -1;                // >= 0: named by position, "<mlp prefix>.<index>.weight/.bias" (nn.Sequential)
  std::string weight;            // tensor [out, in]
  std::string bias;              // tensor [out]; empty when has_bias is false
  bool has_bias = true;          // false: "bias": null in the spec (nn.Linear(bias=False))
  Activation activation = Activation::None;
  int weight_bits = 0;           // 0: the model's weight_bits
  int expect_out = 0;            // 0: any; else the weight's rows must match
};

/// Cell of the recurrent stage: spec key "lstm" or "gru".
enum class Cell { Lstm, Gru };
const char* cell_name(Cell c) noexcept;      // "lstm" / "gru" (spec key, report kind)
const char* cell_title(Cell c) noexcept;     // "LSTM" / "GRU"
constexpr int cell_gates(Cell c) noexcept { return c == Cell::Lstm ? 4 : 3; }

/// The recurrent stage of a spec ("lstm": {...} or "gru": {...}; same fields).
struct LstmSpec {
  Cell cell = Cell::Lstm;
  std::string prefix;            // "" or e.g. "lstm" (names become "lstm.weight_ih_l0")
  int hidden_size = 0;           // 0: from the tensors; else must match
  int weight_bits = 0;           // 0: the model's weight_bits
  int num_layers = 1;            // stacked layers: tensors "_l0", "_l1", ... (nn.LSTM/GRU(num_layers=N))
  bool has_bias = true;          // false: "bias": null (bias=False), no bias_ih/bias_hh tensors
  std::string tensor(const std::string& base) const { return prefix.empty() ? base : prefix + "." + base; }
};

struct ModelSpec {
  std::string path;              // the spec file (for messages and relative paths)
  std::string name;              // C++ identifier: namespace quadfx::weights::<name>
  std::string comment;           // free text, carried into the generated files' banner
  std::string weights;           // safetensors path, relative to the spec's folder
  std::string calibration;       // safetensors path, relative to the spec's folder
  int input_size = 0;
  int weight_bits = 16;          // 8 or 16
  double headroom = 1.25;        // activation format covers headroom x calibrated max |x|
  VectorSource input_mean, input_std;
  double input_clip = 0.0;       // 0: no clip; else normalised input clipped to +-clip
  std::optional<LstmSpec> lstm;  // the recurrent stage (LSTM or GRU cells, see LstmSpec::cell)
  std::string mlp_prefix;        // "mlp.prefix": what "index" layers are named under
  std::vector<DenseSpec> mlp;
  VectorSource output_scale, output_offset;
  bool count_saturations = false;  // generated Model::saturations() (spec field "count_saturations")
  std::vector<std::string> ignore_tensors;  // tensors of the file the spec leaves out on purpose

  /// Paths resolved against the spec's folder.
  std::string weights_path() const;
  std::string calibration_path() const;
};

/// Kind of a JSON input of `generate`, read from its content: a decision table has the field
/// "com_height_offset_m", a model spec has "weights". Error naming the file otherwise.
enum class InputKind { ModelSpec, DecisionTable };
InputKind detect_input_kind(const std::string& text, const std::string& path);

/// Parses a spec file; Error naming the file and the field on any problem.
ModelSpec parse_spec(const std::string& path);
ModelSpec parse_spec_text(const std::string& text, const std::string& path);

/// The spec file's text for `spec` (2-space JSON, keys sorted, trailing newline): the one writer
/// of specs (trainer exports, `quadfx-codegen example`). parse_spec_text(spec_text(s)) gives s
/// back; Error when the result would not parse (so no writer emits a spec codegen refuses).
std::string spec_text(const ModelSpec& spec);
/// spec_text(spec) written to `path` through a temp file + rename.
void write_spec(const std::string& path, const ModelSpec& spec);

struct DenseWeights {
  int in = 0, out = 0;
  std::vector<double> w;          // [out][in] row-major
  std::vector<double> b;          // [out] (zeros without a bias)
  Activation activation = Activation::None;
  int weight_bits = 16;
  std::string weight_name, bias_name;  // bias_name "" without a bias
};

/// One recurrent layer (LSTM or GRU cell); G = cell_gates(cell) gates of H rows each.
struct LstmWeights {
  Cell cell = Cell::Lstm;
  int in = 0, hidden = 0;
  std::vector<double> w_ih;       // [G*H][in]
  std::vector<double> w_hh;       // [G*H][H]
  std::vector<double> b;          // [G*H] input-side bias: bias_ih + bias_hh (GRU n rows: bias_ih only); zeros without bias
  std::vector<double> b_hh;       // GRU: [3H] recurrent-side bias, b_hn on the n rows, zeros on r, z; LSTM: empty
  int weight_bits = 16;
  std::string prefix;
  int layer = 0;                  // index in the stack (tensor suffix _l<layer>)
  bool has_bias = true;
  int gate_rows() const noexcept { return cell_gates(cell) * hidden; }
  std::string tensor(const std::string& base) const {  // "lstm.weight_ih_l1" for base "weight_ih"
    return (prefix.empty() ? "" : prefix + ".") + base + "_l" + std::to_string(layer);
  }
};

/// A spec with its tensors loaded, shapes checked and chained.
struct ResolvedModel {
  ModelSpec spec;
  std::string weights_path;
  std::vector<LstmWeights> lstm;                 // stacked recurrent layers, LSTM or GRU (empty: none)
  std::vector<DenseWeights> dense;
  std::vector<double> input_mean, input_std;     // size input_size (identity: 0 / 1)
  std::vector<double> output_scale, output_offset;  // size output_size (identity: 1 / 0)
  std::vector<std::string> used_tensors;         // every tensor of the file the model reads
  std::vector<std::string> unused_tensors;       // tensors of the file the spec neither uses nor ignores
  std::vector<std::string> ignored_tensors;      // unused on purpose: spec's ignore_tensors, or training-only
                                                 // action noise (std, action_std, log_std)
  std::map<std::string, int> dtypes;             // dtype -> number of used tensors stored in it

  int input_size() const noexcept { return spec.input_size; }
  int output_size() const noexcept;
};

/// Loads the tensors named by the spec from `weights` and checks them against the spec.
ResolvedModel resolve_model(const ModelSpec& spec, const TensorFile& weights);

}  // namespace quadfx::codegen
