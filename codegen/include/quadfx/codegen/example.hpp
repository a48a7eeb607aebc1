// Seeded example models: random-but-deterministic weights, spec and calibration set, so the
// pipeline (codegen, firmware, benchmarks) runs before training has produced real weights.
// The files go through the project's safetensors writer with PyTorch names.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace quadfx::codegen {

struct ExampleOptions {
  std::string name = "example_policy";
  std::string kind = "mlp";          // "mlp" (nn.Sequential "actor"), "lstm" (nn.LSTM "lstm" + "head" Linear) or "gru" (nn.GRU "gru" + head)
  std::vector<int> sizes;            // mlp: input, hidden..., output; lstm/gru: input, hidden, head output (0: none)
  int layers = 1;                    // lstm/gru: stacked layers (num_layers)
  std::string activation = "elu";    // hidden activation of an mlp
  int weight_bits = 16;
  std::uint64_t seed = 1;
  int calib_samples = 256;           // mlp: rows; lstm/gru: sequences of calib_steps
  int calib_steps = 50;
};

/// Writes <dir>/<name>.safetensors, <name>.calib.safetensors and <name>.spec.json.
void write_example(const ExampleOptions& options, const std::string& dir);

/// Deterministic generator (splitmix64) with uniform and normal draws, identical everywhere.
class SeededRng {
 public:
  explicit SeededRng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() noexcept;
  double uniform() noexcept;                 // [0, 1)
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }
  double normal() noexcept;                  // N(0, 1), Box-Muller

 private:
  std::uint64_t state_;
};

}  // namespace quadfx::codegen
