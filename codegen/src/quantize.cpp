#include "quadfx/codegen/quantize.hpp"

#include <algorithm>
#include <array>
#include <utility>
#include <cmath>
#include <limits>

#include "quadfx/codegen/error.hpp"
#include "quadfx/kernels/activations.hpp"
#include "quadfx/kernels/gru.hpp"

namespace quadfx::codegen {

namespace {

// Row `row`'s bias b as the kernels' int64 accumulator start, at the accumulator scale
// 2^-in_frac * s_w[row]. It fits unless |b| is more than about 2^32 (int16 weights, Q0.15 input)
// times the row's largest weight; then the row's weight scale is coarsened until |b| lands at
// 2^61 (half the kernels' limit, Dense::kMaxBias = 2^62) and the row is quantised again from its
// float weights (which, that small against the bias, mostly become 0). Returns true in
// `coarsened` when it did.
std::int64_t fit_bias(double b, int in_frac, QuantMatrix& m, const std::vector<double>& w, int row, bool& coarsened) {
  constexpr double kLimit = 4611686018427387904.0;  // 2^62 = kern::Dense<>::kMaxBias
  coarsened = false;
  double acc_scale = std::ldexp(m.scale[row], -in_frac);
  if (!(std::fabs(b / acc_scale) < kLimit)) {
    coarsened = true;
    m.scale[row] = std::ldexp(std::fabs(b), in_frac - 61);
    acc_scale = std::ldexp(m.scale[row], -in_frac);
    const double qmax = std::ldexp(1.0, m.bits - 1) - 1.0;
    for (int c = 0; c < m.cols; ++c) {
      const std::size_t i = static_cast<std::size_t>(row) * m.cols + c;
      m.q[i] = static_cast<std::int32_t>(std::clamp(std::floor(w[i] / m.scale[row] + 0.5), -qmax, qmax));
    }
  }
  return static_cast<std::int64_t>(std::floor(b / acc_scale + 0.5));
}

// kern::make_requant clamps factors of 2^30 and above; a factor that large means the weights
// are far outside what the activation formats can carry, so refuse it instead.
// A bias that coarsened its row (fit_bias) is what makes the factor large: `bias_tensor` names it.
kern::Requant checked_requant(double factor, const std::string& file, const std::string& tensor, int row,
                              const std::string* bias_tensor = nullptr) {
  if (!(factor < std::ldexp(1.0, 30))) {
    if (bias_tensor != nullptr)
      fail_tensor(file, *bias_tensor, "element " + std::to_string(row) + ": requantisation factor " + num_text(factor) +
                                          " is beyond the kernels' range (< 2^30): the bias is too large for int16 activations");
    fail_tensor(file, tensor, "row " + std::to_string(row) + ": requantisation factor " + num_text(factor) +
                                  " is beyond the kernels' range (< 2^30): the weights are too large for int16 activations");
  }
  return kern::make_requant(factor);
}

// The float projections of one LSTM step apart, as the kernel requantises and saturates each
// before their sum: W_ih x + b (b = b_ih + b_hh) and W_hh h (h of the previous step).
void add_projection_ranges(const LstmWeights& l, const std::vector<double>& x, const std::vector<double>& h, Range& gx, Range& gh) {
  for (int r = 0; r < l.gate_rows(); ++r) {
    double ax = l.b[r], ah = 0.0;
    for (int i = 0; i < l.in; ++i) ax += l.w_ih[static_cast<std::size_t>(r) * l.in + i] * x[i];
    for (int j = 0; j < l.hidden; ++j) ah += l.w_hh[static_cast<std::size_t>(r) * l.hidden + j] * h[j];
    gx.add(ax);
    gh.add(ah);
  }
}

// Gate and cell formats of a recurrent layer. A GRU, a single LSTM and the first layer of a
// stack keep the kernels' defaults (Q3.12, Q4.11). Later LSTM layers read the previous layer's
// h and their gates and cell states come out small (PyTorch's initialisation: gates within
// +-0.5, c within +-0.4, h within +-0.2 in a 45 -> 64 -> 64 stack), where Q3.12 and Q4.11
// rounding dominated the error; they get formats from headroom x the calibrated maxima
// instead, never coarser than the defaults (beyond +-8 the gates saturate anyway).
void choose_cell_formats(QuantLstm& ql, std::size_t stack_index, double headroom) {
  if (ql.cell != Cell::Lstm || stack_index == 0) return;
  const double gates = std::max({ql.gate_range.absmax(), ql.gx_range.absmax(), ql.gh_range.absmax()});
  ql.gate_frac = std::max(kern::kLstmDefaultGateFrac, choose_frac_bits(gates, headroom));
  ql.cell_frac = std::max(kern::kLstmDefaultCellFrac, choose_frac_bits(ql.c_range.absmax(), headroom));
}

// The generated wrapper computes y = net * scale + offset in float: refused when that can leave
// float range for a net value the output format holds (|net| <= 2^(15-F)), e.g. scale 3e38.
void check_output_scaling(const ResolvedModel& m, int output_frac) {
  const double net_max = std::ldexp(1.0, 15 - output_frac);
  const double float_max = static_cast<double>(std::numeric_limits<float>::max());
  for (std::size_t i = 0; i < m.output_scale.size(); ++i) {
    const double scale = m.output_scale[i], offset = m.output_offset[i];
    if (!(std::fabs(scale) * net_max + std::fabs(offset) <= float_max))
      fail(m.spec.path, "field 'output.scale' / 'output.offset': output " + std::to_string(i) + " = net * " + num_text(scale) + " + " +
                            num_text(offset) + " overflows float for |net| up to " + num_text(net_max) + " (the output format's range)");
  }
}

}  // namespace

std::size_t Calibration::samples() const noexcept {
  std::size_t n = 0;
  for (const auto& s : sequences) n += s.size();
  return n;
}

Calibration calibration_from_tensor(const Tensor& t, const std::string& path, int expected_width, bool recurrent) {
  Calibration c;
  c.path = path;
  std::int64_t S = 0, T = 0, W = 0;
  if (t.shape.size() == 2 && recurrent) {
    fail_tensor(path, "inputs", "shape [" + std::to_string(t.shape[0]) + ", " + std::to_string(t.shape[1]) +
                                    "]: a recurrent model needs sequences [sequences, steps, input] (the state is reset at "
                                    "each sequence); write [1, N, input] if the rows are one sequence");
  } else if (t.shape.size() == 2) {
    S = t.shape[0];
    T = 1;
    W = t.shape[1];
  } else if (t.shape.size() == 3) {
    S = t.shape[0];
    T = t.shape[1];
    W = t.shape[2];
  } else {
    fail_tensor(path, "inputs", "shape must be [N, input] (MLP) or [sequences, steps, input], got " + std::to_string(t.shape.size()) + " dimensions");
  }
  if (W != expected_width)
    fail_tensor(path, "inputs", "calibration width " + std::to_string(W) + " does not match the model's input_size " +
                                    std::to_string(expected_width));
  if (S * T == 0) fail_tensor(path, "inputs", "holds no samples");
  for (std::size_t i = 0; i < t.values.size(); ++i)
    if (!(std::fabs(t.values[i]) <= static_cast<double>(std::numeric_limits<float>::max())))
      fail_tensor(path, "inputs", "element " + std::to_string(i) + " (" + num_text(t.values[i]) + ") is beyond float range");
  c.width = static_cast<int>(W);
  if (!recurrent) {  // independent rows: one "sequence" of one step each
    S *= T;
    T = 1;
  }
  c.sequences.resize(static_cast<std::size_t>(S));
  for (std::int64_t s = 0; s < S; ++s)
    for (std::int64_t k = 0; k < T; ++k) {
      const auto begin = t.values.begin() + (s * T + k) * W;
      c.sequences[static_cast<std::size_t>(s)].emplace_back(begin, begin + W);
    }
  return c;
}

Calibration read_calibration(const std::string& path, int expected_width, bool recurrent) {
  const TensorFile f = read_safetensors(path);
  return calibration_from_tensor(f.get("inputs"), path, expected_width, recurrent);
}

int choose_frac_bits(double absmax, double headroom) noexcept {
  const double v = absmax * headroom;
  if (!(v > 0.0)) return 15;
  int int_bits = 0;
  while (int_bits < 15 && std::ldexp(1.0, int_bits) <= v) ++int_bits;
  return 15 - int_bits;
}

void Range::add(double v) noexcept {
  if (empty) {
    min = max = v;
    empty = false;
  } else {
    min = std::min(min, v);
    max = std::max(max, v);
  }
}
double Range::absmax() const noexcept { return empty ? 0.0 : std::max(std::fabs(min), std::fabs(max)); }

QuantMatrix quantize_matrix(const std::vector<double>& w, int rows, int cols, int bits) {
  QuantMatrix m;
  m.rows = rows;
  m.cols = cols;
  m.bits = bits;
  m.q.resize(static_cast<std::size_t>(rows) * cols);
  m.scale.resize(rows);
  const double qmax = std::ldexp(1.0, bits - 1) - 1.0;
  const double tiny = static_cast<double>(std::numeric_limits<float>::min());
  for (int r = 0; r < rows; ++r) {
    double amax = 0.0;
    for (int c = 0; c < cols; ++c) amax = std::max(amax, std::fabs(w[static_cast<std::size_t>(r) * cols + c]));
    m.absmax = std::max(m.absmax, amax);
    if (!(amax >= tiny)) {  // zero or subnormal row: amax / qmax could underflow to 0 (w / 0 = NaN)
      m.scale[r] = 1.0;
      continue;             // q stays 0
    }
    const double s = amax / qmax;
    m.scale[r] = s;
    for (int c = 0; c < cols; ++c) {
      const double q = std::floor(w[static_cast<std::size_t>(r) * cols + c] / s + 0.5);
      m.q[static_cast<std::size_t>(r) * cols + c] = static_cast<std::int32_t>(std::clamp(q, -qmax, qmax));
    }
  }
  return m;
}

std::size_t QuantDense::weight_bytes() const noexcept {
  return static_cast<std::size_t>(in) * out * (w.bits / 8) + static_cast<std::size_t>(out) * (8 + 8);
}
std::size_t QuantLstm::weight_bytes() const noexcept {  // weights, int64 bias(es), two requants per gate row
  return macs() * static_cast<std::size_t>(w_ih.bits / 8) + static_cast<std::size_t>(gate_rows()) * (8 + 8 + 8) + bias_hh.size() * 8;
}

int QuantModel::output_frac() const noexcept {
  if (!dense.empty()) return dense.back().out_frac;
  return 15;  // recurrent h
}

QuantModel quantize_model(const FloatModel& fm, const Calibration& calib) {
  const ResolvedModel& m = fm.model();
  QuantModel q;
  q.name = m.spec.name;
  q.input_size = m.input_size();
  q.output_size = m.output_size();
  q.count_saturations = m.spec.count_saturations;
  const double headroom = m.spec.headroom;

  // 1. Float ranges over the calibration set.
  Range in_range;
  std::vector<Range> gate_range(m.lstm.size()), c_range(m.lstm.size()), h_range(m.lstm.size());
  std::vector<Range> gx_range(m.lstm.size()), gh_range(m.lstm.size());
  std::vector<Range> pre(m.dense.size()), post(m.dense.size());
  std::vector<double> x(m.input_size()), out(m.output_size());
  Trace tr;
  // LSTM layers k >= 1 of a stack also need the float projections apart, which read the h of
  // the previous step (choose_cell_formats); it is kept only when there is such a layer.
  bool stacked_lstm = false;
  for (std::size_t k = 1; k < m.lstm.size(); ++k) stacked_lstm = stacked_lstm || m.lstm[k].cell == Cell::Lstm;
  std::vector<std::vector<double>> h_before;  // reused across steps
  for (const auto& seq : calib.sequences) {
    FloatModel::State st = fm.make_state();
    for (const auto& raw : seq) {
      fm.normalise(raw.data(), x.data());
      if (stacked_lstm) h_before = st.h;
      fm.forward_normalised(x.data(), &st, out.data(), &tr);
      for (double v : tr.input) in_range.add(v);
      for (std::size_t k = 0; k < m.lstm.size(); ++k) {
        if (k > 0 && m.lstm[k].cell == Cell::Lstm)
          add_projection_ranges(m.lstm[k], tr.lstm_h[k - 1], h_before[k], gx_range[k], gh_range[k]);
        for (double v : tr.lstm_gates[k]) gate_range[k].add(v);
        for (double v : tr.lstm_c[k]) c_range[k].add(v);
        for (double v : tr.lstm_h[k]) h_range[k].add(v);
      }
      for (std::size_t l = 0; l < m.dense.size(); ++l) {
        for (double v : tr.dense_pre[l]) pre[l].add(v);
        for (double v : tr.dense_out[l]) post[l].add(v);
      }
    }
  }
  q.input_range = in_range;
  double in_bound = in_range.absmax() * headroom;
  if (m.spec.input_clip > 0.0) in_bound = std::min(in_bound, m.spec.input_clip);
  q.input_frac = choose_frac_bits(in_bound, 1.0);

  int frac = q.input_frac;
  for (std::size_t k = 0; k < m.lstm.size(); ++k) {
    const LstmWeights& l = m.lstm[k];
    QuantLstm ql;
    ql.cell = l.cell;
    ql.in = l.in;
    ql.hidden = l.hidden;
    ql.in_frac = frac;
    ql.prefix = l.prefix;
    ql.layer = l.layer;
    ql.has_bias = l.has_bias;
    const int rows = l.gate_rows();
    ql.w_ih = quantize_matrix(l.w_ih, rows, l.in, l.weight_bits);
    ql.w_hh = quantize_matrix(l.w_hh, rows, l.hidden, l.weight_bits);
    ql.gate_range = gate_range[k];
    ql.c_range = c_range[k];
    ql.h_range = h_range[k];
    ql.gx_range = gx_range[k];
    ql.gh_range = gh_range[k];
    choose_cell_formats(ql, k, headroom);
    const std::string sfx = "_l" + std::to_string(l.layer);
    const std::string bias_name = l.cell == Cell::Gru ? l.tensor("bias_ih") + " (+ bias_hh" + sfx + " rows r, z)"
                                                      : l.tensor("bias_ih") + " + bias_hh" + sfx;
    const std::string bias_hh_name = l.tensor("bias_hh");
    for (int r = 0; r < rows; ++r) {
      bool wide_x = false, wide_h = false;
      ql.bias.push_back(fit_bias(l.b[r], frac, ql.w_ih, l.w_ih, r, wide_x));
      if (l.cell == Cell::Gru) ql.bias_hh.push_back(fit_bias(l.b_hh[r], 15, ql.w_hh, l.w_hh, r, wide_h));
      const double acc_x = std::ldexp(ql.w_ih.scale[r], -frac);
      const double acc_h = std::ldexp(ql.w_hh.scale[r], -15);
      ql.requant_ih.push_back(checked_requant(acc_x / std::ldexp(1.0, -ql.gate_frac), m.weights_path, l.tensor("weight_ih"), r,
                                              wide_x ? &bias_name : nullptr));
      ql.requant_hh.push_back(checked_requant(acc_h / std::ldexp(1.0, -ql.gate_frac), m.weights_path, l.tensor("weight_hh"), r,
                                              wide_h ? &bias_hh_name : nullptr));
    }
    q.lstm.push_back(ql);
    frac = 15;  // h in Q0.15
  }
  for (std::size_t li = 0; li < m.dense.size(); ++li) {
    const DenseWeights& d = m.dense[li];
    QuantDense qd;
    qd.in = d.in;
    qd.out = d.out;
    qd.activation = d.activation;
    qd.in_frac = frac;
    qd.weight_name = d.weight_name;
    qd.bias_name = d.bias_name;
    qd.pre_range = pre[li];
    qd.out_range = post[li];
    qd.w = quantize_matrix(d.w, d.out, d.in, d.weight_bits);
    const bool table_in = d.activation == Activation::Tanh || d.activation == Activation::Sigmoid;
    qd.pre_frac = table_in ? 12 : choose_frac_bits(pre[li].absmax(), headroom);
    qd.out_frac = table_in ? 15 : qd.pre_frac;
    for (int o = 0; o < d.out; ++o) {
      bool wide = false;
      qd.bias.push_back(fit_bias(d.b[o], frac, qd.w, d.w, o, wide));
      const double acc = std::ldexp(qd.w.scale[o], -frac);
      qd.requant.push_back(checked_requant(acc / std::ldexp(1.0, -qd.pre_frac), m.weights_path, d.weight_name, o,
                                           wide ? &d.bias_name : nullptr));
    }
    frac = qd.out_frac;
    q.dense.push_back(std::move(qd));
  }
  check_output_scaling(m, q.output_frac());
  return q;
}

}  // namespace quadfx::codegen
