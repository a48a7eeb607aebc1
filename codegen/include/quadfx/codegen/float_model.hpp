// Runtime float model: the spec's network on its float weights, for the host only.
//
// codegen's report compares the generated integer network with it, and the simulator's
// `--float` mode runs it instead of the fixed-point code. It applies exactly what the
// generated float wrapper applies: x = clip((raw - mean) / std, +-clip), the network, then
// y = net * scale + offset. Arithmetic is double.
#pragma once

#include <string>
#include <vector>

#include "quadfx/codegen/spec.hpp"

namespace quadfx::codegen {

/// Values seen inside the network during one forward call (for calibration).
struct Trace {
  std::vector<double> input;                  // normalised input
  std::vector<std::vector<double>> lstm_gates;    // per recurrent layer: gate pre-activations (LSTM i, f, g, o; GRU r, z, n)
  std::vector<std::vector<double>> lstm_c, lstm_h;  // per recurrent layer: new cell (empty for a GRU) and hidden state
  std::vector<std::vector<double>> dense_pre; // per dense layer: W x + b
  std::vector<std::vector<double>> dense_out; // per dense layer: activation(W x + b)
};

class FloatModel {
 public:
  /// Caller-owned recurrent state, one h and c per stacked layer (c empty for a GRU; no layers
  /// for an MLP).
  struct State {
    std::vector<std::vector<double>> h, c;
    void reset() {
      for (auto& v : h) std::fill(v.begin(), v.end(), 0.0);
      for (auto& v : c) std::fill(v.begin(), v.end(), 0.0);
    }
  };

  explicit FloatModel(ResolvedModel model) : model_(std::move(model)) {}

  const ResolvedModel& model() const noexcept { return model_; }
  int input_size() const noexcept { return model_.input_size(); }
  int output_size() const noexcept { return model_.output_size(); }
  bool has_lstm() const noexcept { return !model_.lstm.empty(); }  // a recurrent stage (LSTM or GRU)
  State make_state() const;

  /// x[i] = clip((raw[i] - mean[i]) / std[i], -clip, clip).
  void normalise(const double* raw, double* x) const;
  /// Normalised input -> network output (before output scaling). `state` may be null for an
  /// MLP; a recurrent model advances it by one step. `trace` (optional) records inner values.
  void forward_normalised(const double* x, State* state, double* net_out, Trace* trace = nullptr) const;
  /// Raw input -> scaled output: normalise, network, y = net * scale + offset.
  void forward(const double* raw, State* state, double* out) const;
  /// Convenience for callers with floats (the simulator).
  void forward(const float* raw, State* state, float* out) const;

 private:
  ResolvedModel model_;
};

double apply_activation(Activation a, double x) noexcept;

/// Parses the spec, reads its weights (`weights_path` overrides the spec's) and resolves.
FloatModel load_float_model(const std::string& spec_path, const std::string& weights_path = "");

}  // namespace quadfx::codegen
