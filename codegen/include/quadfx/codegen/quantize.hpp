// Fixed-point choice for a resolved model, and an integer runner that computes exactly what
// the generated code computes on the target (it calls the same kernel primitives).
//
// Scheme (int16 activations "Q(15-F).F", int8/int16 weights with per-output-channel scales):
// - input: F from max |normalised input| over the calibration set x headroom (or the clip,
//   which bounds it exactly).
// - dense layer: weight scale s_w[o] = max_i |W[o][i]| / (2^(bits-1) - 1), W_q = round(W / s_w)
//   (symmetric, per output channel); bias int64 at the accumulator scale 2^-F_in * s_w[o] (the
//   kernels' accumulator start; a bias beyond 2^62 there coarsens s_w[o] until it fits);
//   pre-activation format F_pre from the calibrated max |W x + b| x headroom, forced to Q3.12
//   before tanh/sigmoid (the tables' input); requant[o] = make_requant(2^-F_in s_w[o] / 2^-F_pre).
//   Output format: F_pre (none/relu/elu) or Q0.15 (tanh/sigmoid).
// - LSTM: the kernels' formats (see lstm.hpp): x in F_in, h in Q0.15; a single LSTM and the
//   first layer of a stack keep the default gate pre-activations Q3.12 and c Q4.11; layers
//   k >= 1 of a stack take the gate format from headroom x the calibrated max of |W_ih x + b|,
//   |W_hh h| and their sum (F in [12, 15]) and the cell format from headroom x max |c|
//   (F in [11, 15]): their gates and cell states are small, and Q3.12 / Q4.11 rounding
//   dominated their error. Weights per gate row as above.
// - GRU: the same formats without c (gru.hpp); b_hn is a bias of the recurrent projection, at
//   the h accumulator's scale.
// "Fraction bits" F is chosen so that headroom x max |v| < 2^(15-F): F = 15 - ceil(log2(.)),
// clamped to [0, 15].
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "quadfx/codegen/float_model.hpp"
#include "quadfx/kernels/lstm.hpp"
#include "quadfx/kernels/qformat.hpp"

namespace quadfx::codegen {

/// Calibration inputs as sequences (an MLP's rows are sequences of length 1).
struct Calibration {
  std::string path;
  int width = 0;
  std::vector<std::vector<std::vector<double>>> sequences;  // [sequence][step][input]
  std::size_t samples() const noexcept;
};

/// Reads tensor "inputs": [N, width] rows for an MLP, [S, T, width] (S sequences of T steps;
/// the LSTM state is reset at each sequence start) for a recurrent model, which refuses
/// [N, width]. An MLP takes [S, T, width] as S x T independent rows. Every value must be a
/// finite float.
Calibration read_calibration(const std::string& path, int expected_width, bool recurrent);
Calibration calibration_from_tensor(const Tensor& t, const std::string& path, int expected_width, bool recurrent);

/// Smallest-error fraction bits for values with max |v| = absmax and the given headroom.
int choose_frac_bits(double absmax, double headroom) noexcept;

struct Range {
  double min = 0.0, max = 0.0;
  bool empty = true;
  void add(double v) noexcept;
  double absmax() const noexcept;
};

/// Per-output-channel symmetric quantisation of a row-major [rows][cols] matrix. A row whose
/// max |w| is below FLT_MIN (all zero, or subnormal: its scale would underflow) is quantised
/// as zeros with scale 1.
struct QuantMatrix {
  int rows = 0, cols = 0, bits = 16;
  std::vector<std::int32_t> q;      // row-major, in [-(2^(bits-1)-1), 2^(bits-1)-1]
  std::vector<double> scale;        // per row: real value of one LSB
  double absmax = 0.0;
};
QuantMatrix quantize_matrix(const std::vector<double>& w, int rows, int cols, int bits);

struct QuantDense {
  int in = 0, out = 0;
  Activation activation = Activation::None;
  int in_frac = 0, pre_frac = 0, out_frac = 0;
  QuantMatrix w;
  std::vector<std::int64_t> bias;         // accumulator scale
  std::vector<kern::Requant> requant;     // accumulator -> pre-activation format
  Range pre_range, out_range;             // calibrated float ranges
  std::string weight_name, bias_name;
  std::size_t weight_bytes() const noexcept;
  std::size_t macs() const noexcept { return static_cast<std::size_t>(in) * out; }
};

/// One recurrent layer (LSTM or GRU cell), G = cell_gates(cell) gates of H rows.
struct QuantLstm {
  Cell cell = Cell::Lstm;
  int in = 0, hidden = 0;
  int in_frac = 0;                        // format of x
  QuantMatrix w_ih, w_hh;                 // [G*H][in], [G*H][H]
  std::vector<std::int64_t> bias;         // [G*H] at the scale of the x accumulator
  std::vector<std::int64_t> bias_hh;      // GRU: [3H] at the scale of the h accumulator (b_hn); LSTM: empty
  std::vector<kern::Requant> requant_ih;  // x accumulator -> gate format
  std::vector<kern::Requant> requant_hh;  // h accumulator -> gate format
  int gate_frac = kern::kLstmDefaultGateFrac;  // gate projections and pre-activations in Q(15-F).F (GRU: Q3.12)
  int cell_frac = kern::kLstmDefaultCellFrac;  // LSTM c in Q(15-F).F
  Range gate_range, c_range, h_range;
  Range gx_range, gh_range;               // LSTM: the float projections W_ih x + b and W_hh h apart
  std::string prefix;
  int layer = 0;                          // index in the stack
  bool has_bias = true;
  std::size_t weight_bytes() const noexcept;
  int gate_rows() const noexcept { return cell_gates(cell) * hidden; }
  std::size_t macs() const noexcept { return static_cast<std::size_t>(gate_rows()) * (in + hidden); }
};

struct QuantModel {
  std::string name;
  int input_size = 0, output_size = 0;
  int input_frac = 0;
  Range input_range;
  std::vector<QuantLstm> lstm;            // stacked recurrent layers, LSTM or GRU (empty: none)
  std::vector<QuantDense> dense;
  bool count_saturations = false;
  int output_frac() const noexcept;
};

/// Chooses every format from the weights and the calibrated float activations.
QuantModel quantize_model(const FloatModel& model, const Calibration& calib);

/// Integer network, step by step, with the kernels' primitives: bit-identical to the
/// generated `forward`.
class IntRunner {
 public:
  explicit IntRunner(const QuantModel& q);
  void reset();
  /// in: input_size int16 in Q(15-input_frac); out: output_size int16 in Q(15-output_frac).
  void forward(const std::int16_t* in, std::int16_t* out);

  /// Saturation counts since construction: per stage (each recurrent layer, then each dense
  /// layer), how many int16 pre-activations hit -32768 or 32767, out of how many.
  struct Saturation {
    std::size_t saturated = 0, total = 0;
  };
  const std::vector<Saturation>& saturation() const noexcept { return sat_; }
  /// What the generated Model::forward counts for saturations() in the last call: dense
  /// pre-activations, LSTM cell states and GRU hidden states at the int16 rails.
  std::uint32_t last_call_saturations() const noexcept { return last_sat_; }

 private:
  const QuantModel& q_;
  std::vector<std::vector<std::int16_t>> h_, c_;
  std::vector<Saturation> sat_;
  std::uint32_t last_sat_ = 0;
};

/// The float wrapper's input step, in float as the generated code does it. Returns how many
/// inputs hit the int16 rails (what the generated quantize_input counts).
std::uint32_t quantize_input(const ResolvedModel& m, int input_frac, const float* raw, std::int16_t* out);
/// The float wrapper's output step.
void dequantize_output(const ResolvedModel& m, int output_frac, const std::int16_t* in, float* out);

}  // namespace quadfx::codegen
