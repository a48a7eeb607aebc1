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

using kern::q15_t;

template <int F>
q15_t from_float_frac(float v) noexcept {
  return kern::Q<15 - F, F>::from_float(v);
}
template <int F>
q15_t elu_frac(q15_t v) noexcept {
  return kern::elu_q<F>(v);
}

template <std::size_t... I>
constexpr auto from_float_table(std::index_sequence<I...>) {
  return std::array<q15_t (*)(float) noexcept, sizeof...(I)>{&from_float_frac<static_cast<int>(I)>...};
}
template <std::size_t... I>
constexpr auto elu_table(std::index_sequence<I...>) {
  return std::array<q15_t (*)(q15_t) noexcept, sizeof...(I)>{&elu_frac<static_cast<int>(I)>...};
}
// tanh / sigmoid on inputs with 12 + I fraction bits (LSTM gate and cell formats).
template <std::size_t... I>
constexpr auto tanh_from_table(std::index_sequence<I...>) {
  return std::array<q15_t (*)(q15_t) noexcept, sizeof...(I)>{&kern::tanh_q15_from<12 + static_cast<int>(I)>...};
}
template <std::size_t... I>
constexpr auto sigmoid_from_table(std::index_sequence<I...>) {
  return std::array<q15_t (*)(q15_t) noexcept, sizeof...(I)>{&kern::sigmoid_q15_from<12 + static_cast<int>(I)>...};
}
constexpr auto kFromFloat = from_float_table(std::make_index_sequence<16>{});
constexpr auto kElu = elu_table(std::make_index_sequence<16>{});
constexpr auto kTanhFrom = tanh_from_table(std::make_index_sequence<4>{});
constexpr auto kSigmoidFrom = sigmoid_from_table(std::make_index_sequence<4>{});

std::int64_t exact_dot(const std::int32_t* w, const std::int16_t* x, int n) {
  std::int64_t acc = 0;
  for (int i = 0; i < n; ++i) acc += static_cast<std::int64_t>(w[i]) * x[i];
  return acc;
}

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

namespace {
bool at_rail(std::int16_t v) noexcept { return v == 32767 || v == -32768; }
}  // namespace

IntRunner::IntRunner(const QuantModel& q) : q_(q), sat_(q.lstm.size() + q.dense.size()) {
  for (const QuantLstm& l : q.lstm) {
    h_.emplace_back(static_cast<std::size_t>(l.hidden), std::int16_t{0});
    c_.emplace_back(static_cast<std::size_t>(l.cell == Cell::Lstm ? l.hidden : 0), std::int16_t{0});
  }
}

void IntRunner::reset() {
  for (auto& v : h_) std::fill(v.begin(), v.end(), std::int16_t{0});
  for (auto& v : c_) std::fill(v.begin(), v.end(), std::int16_t{0});
}

void IntRunner::forward(const std::int16_t* in, std::int16_t* out) {
  std::vector<std::int16_t> cur(in, in + q_.input_size);
  last_sat_ = 0;
  std::size_t stage = 0;
  for (std::size_t k = 0; k < q_.lstm.size(); ++k, ++stage) {
    const QuantLstm& l = q_.lstm[k];
    std::vector<std::int16_t>& h = h_[k];
    std::vector<std::int16_t>& c = c_[k];
    const int H = l.hidden;
    std::vector<std::int16_t> gx(static_cast<std::size_t>(l.gate_rows())), gh(gx.size());
    for (int r = 0; r < l.gate_rows(); ++r) {
      gx[r] = kern::requantize(l.bias[r] + exact_dot(&l.w_ih.q[static_cast<std::size_t>(r) * l.in], cur.data(), l.in), l.requant_ih[r]);
      const std::int64_t bias_h = l.bias_hh.empty() ? 0 : l.bias_hh[r];
      gh[r] = kern::requantize(bias_h + exact_dot(&l.w_hh.q[static_cast<std::size_t>(r) * H], h.data(), H), l.requant_hh[r]);
    }
    if (l.cell == Cell::Gru) {
      // The same operations, in the same order, as kern::Gru::step.
      for (int j = 0; j < H; ++j) {
        const q15_t r_pre = kern::add_sat16(gx[j], gh[j]), z_pre = kern::add_sat16(gx[H + j], gh[H + j]);
        const std::int32_t rg = kern::sigmoid_q15(r_pre), zg = kern::sigmoid_q15(z_pre);
        const q15_t n_pre = kern::gru_n_preactivation(gx[2 * H + j], gh[2 * H + j], rg);
        h[j] = kern::gru_blend(zg, kern::tanh_q15(n_pre), h[j]);
        sat_[stage].saturated += at_rail(r_pre) + at_rail(z_pre) + at_rail(n_pre);
        sat_[stage].total += 3;
        last_sat_ += at_rail(h[j]);
      }
      cur = h;
      continue;
    }
    // The same operations, in the same order, as kern::Lstm<..., gate_frac, cell_frac>::step.
    const auto gate_sigmoid = kSigmoidFrom[static_cast<std::size_t>(l.gate_frac - 12)];
    const auto gate_tanh = kTanhFrom[static_cast<std::size_t>(l.gate_frac - 12)];
    const int cf = l.cell_frac;
    for (int j = 0; j < H; ++j) {
      const std::int32_t ig = gate_sigmoid(kern::add_sat16(gx[j], gh[j]));
      const std::int32_t fg = gate_sigmoid(kern::add_sat16(gx[H + j], gh[H + j]));
      const std::int32_t gg = gate_tanh(kern::add_sat16(gx[2 * H + j], gh[2 * H + j]));
      const std::int32_t og = gate_sigmoid(kern::add_sat16(gx[3 * H + j], gh[3 * H + j]));
      for (int g = 0; g < 4; ++g) sat_[stage].saturated += at_rail(kern::add_sat16(gx[g * H + j], gh[g * H + j]));
      sat_[stage].total += 4;
      const std::int64_t sum = (std::int64_t{1} << (15 - cf)) * (fg * static_cast<std::int32_t>(c[j])) + static_cast<std::int64_t>(ig * gg);
      const q15_t c_new = kern::sat16(kern::rounding_rshift(sum, 30 - cf));
      const std::int32_t t = cf >= 12 ? kTanhFrom[static_cast<std::size_t>(cf - 12)](c_new) : kern::tanh_q15(kern::shl_sat16(c_new, 12 - cf));
      c[j] = c_new;
      h[j] = static_cast<q15_t>(kern::rounding_rshift(og * t, 15));
      last_sat_ += at_rail(c_new);
    }
    cur = h;
  }
  for (const QuantDense& d : q_.dense) {
    std::vector<std::int16_t> nxt(d.out);
    for (int o = 0; o < d.out; ++o) {
      q15_t v = kern::requantize(d.bias[o] + exact_dot(&d.w.q[static_cast<std::size_t>(o) * d.in], cur.data(), d.in), d.requant[o]);
      sat_[stage].saturated += at_rail(v);
      last_sat_ += at_rail(v);
      ++sat_[stage].total;
      switch (d.activation) {
        case Activation::Relu: v = kern::relu_q(v); break;
        case Activation::Elu: v = kElu[static_cast<std::size_t>(d.pre_frac)](v); break;
        case Activation::Tanh: v = kern::tanh_q15(v); break;
        case Activation::Sigmoid: v = kern::sigmoid_q15(v); break;
        case Activation::None: break;
      }
      nxt[o] = v;
    }
    ++stage;
    cur = std::move(nxt);
  }
  std::copy(cur.begin(), cur.end(), out);
}

std::uint32_t quantize_input(const ResolvedModel& m, int input_frac, const float* raw, std::int16_t* out) {
  const auto clip = static_cast<float>(m.spec.input_clip);
  std::uint32_t rails = 0;
  for (int i = 0; i < m.input_size(); ++i) {
    const auto mean = static_cast<float>(m.input_mean[i]);
    const auto inv_std = static_cast<float>(1.0 / m.input_std[i]);
    float v = (raw[i] - mean) * inv_std;
    if (clip > 0.0f) v = v < -clip ? -clip : (v > clip ? clip : v);
    out[i] = kFromFloat[static_cast<std::size_t>(input_frac)](v);
    rails += at_rail(out[i]);
  }
  return rails;
}

void dequantize_output(const ResolvedModel& m, int output_frac, const std::int16_t* in, float* out) {
  for (int i = 0; i < m.output_size(); ++i) {
    const auto scale = static_cast<float>(std::ldexp(m.output_scale[i], -output_frac));
    const auto offset = static_cast<float>(m.output_offset[i]);
    out[i] = static_cast<float>(in[i]) * scale + offset;
  }
}

}  // namespace quadfx::codegen
