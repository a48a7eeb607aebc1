// C++ emitter: a quantised model -> quadfx/weights/<name>.hpp and <name>.cpp below the output
// folder (weights/generated/quadfx/weights/ for the shipped networks).
//
// The header declares the model as a type: one kern::Dense / kern::Lstm alias per layer (sizes
// and weight type as template arguments, chained by static_assert), a Model struct with the
// integer `forward`, the float wrapper `forward_float` (normalise, quantise, forward,
// dequantise, scale) and, for LSTM models, a caller-owned State with reset(). The source holds
// the constexpr packed weights, int64 biases and requantisation constants. Same inputs, same
// bytes: no timestamps, no host-dependent text.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "quadfx/codegen/quantize.hpp"

namespace quadfx::codegen {

/// Kernel API version the emitted code is written against (see the guard in the header).
inline constexpr int kExpectedKernelsVersion = 2;

/// The folder, below an output folder (which is the include root), that holds the generated C++
/// of every model and table: model `name` is "quadfx/weights/<name>.hpp" (and .cpp,
/// .golden.hpp), its symbols in namespace quadfx::weights::<name>. Reports stay in the output
/// folder itself.
inline constexpr const char* kGeneratedIncludeDir = "quadfx/weights";
/// kGeneratedIncludeDir + "/" + file.
inline std::string generated_include_path(const std::string& file) { return std::string(kGeneratedIncludeDir) + "/" + file; }

/// Reorders a row-major [rows][cols] matrix into kern::Dense's packed layout (dense.hpp).
std::vector<std::int32_t> pack_dense_weights(const std::vector<std::int32_t>& row_major, int rows, int cols, int bits);

/// "Q3.12" for 12 fraction bits.
std::string q_name(int frac_bits);

struct EmitInputs {
  std::vector<std::pair<std::string, std::string>> digests;  // label -> "<file> sha256 <hex>"
  std::string comment;                                        // the spec's comment (banner line), or empty
};

std::string emit_model_header(const QuantModel& q, const ResolvedModel& m, const EmitInputs& inputs);
std::string emit_model_source(const QuantModel& q, const ResolvedModel& m, const EmitInputs& inputs);

}  // namespace quadfx::codegen
