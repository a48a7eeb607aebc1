// IntRunner (the integer reference of the generated code, with its saturation counts) and the
// input / output conversions of a quantized model: the same arithmetic as the kernels the
// generated code calls.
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

}  // namespace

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
