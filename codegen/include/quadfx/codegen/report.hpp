// Accuracy report: the generated integer network (IntRunner = the target's integer maths)
// against the float model over the calibration set, plus per-layer formats, sizes, ranges.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "quadfx/codegen/emit.hpp"
#include "quadfx/codegen/quantize.hpp"

namespace quadfx::codegen {

struct Evaluation {
  std::size_t samples = 0, sequences = 0;
  std::vector<double> max_abs, rms;          // per output, in output units (after scaling)
  std::vector<Range> float_out;              // range of the float outputs
  std::vector<IntRunner::Saturation> saturation;  // per stage (LSTM gates, then dense layers)
  // Golden vectors: the first steps of the first calibration sequence, from reset.
  std::vector<std::vector<float>> golden_raw;
  std::vector<std::vector<std::int16_t>> golden_in_q, golden_out_q;
  std::vector<std::vector<float>> golden_out;      // float wrapper output (fixed point)
  std::vector<std::vector<double>> golden_float;   // float model output
  std::vector<std::uint32_t> golden_saturations;   // Model::saturations() after each golden step
};

/// Runs float model and integer network over every calibration sequence (state reset at
/// each sequence start) and measures the error of the float wrapper's output per output.
Evaluation evaluate(const FloatModel& fm, const QuantModel& q, const Calibration& calib, std::size_t golden_steps = 8);

std::string report_markdown(const QuantModel& q, const ResolvedModel& m, const Evaluation& e, const EmitInputs& in);
std::string report_json(const QuantModel& q, const ResolvedModel& m, const Evaluation& e, const EmitInputs& in);

/// <name>.golden.hpp: the golden vectors as constexpr arrays (raw float inputs, integer inputs,
/// integer outputs), for tests on the host and on the board (no heap, header only).
std::string emit_golden_header(const QuantModel& q, const Evaluation& e, const EmitInputs& in);

}  // namespace quadfx::codegen
