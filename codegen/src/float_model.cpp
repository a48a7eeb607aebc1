#include "quadfx/codegen/float_model.hpp"

#include <algorithm>
#include <cmath>

namespace quadfx::codegen {

double apply_activation(Activation a, double x) noexcept {
  switch (a) {
    case Activation::Elu: return x > 0.0 ? x : std::expm1(x);
    case Activation::Tanh: return std::tanh(x);
    case Activation::Relu: return x > 0.0 ? x : 0.0;
    case Activation::Sigmoid: return 1.0 / (1.0 + std::exp(-x));
    case Activation::None: break;
  }
  return x;
}

namespace {
double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }
}  // namespace

FloatModel::State FloatModel::make_state() const {
  State s;
  for (const LstmWeights& l : model_.lstm) {
    s.h.emplace_back(static_cast<std::size_t>(l.hidden), 0.0);
    s.c.emplace_back(static_cast<std::size_t>(l.cell == Cell::Lstm ? l.hidden : 0), 0.0);  // a GRU has no cell state
  }
  return s;
}

void FloatModel::normalise(const double* raw, double* x) const {
  const double clip = model_.spec.input_clip;
  for (int i = 0; i < input_size(); ++i) {
    double v = (raw[i] - model_.input_mean[i]) / model_.input_std[i];
    if (clip > 0.0) v = std::clamp(v, -clip, clip);
    x[i] = v;
  }
}

void FloatModel::forward_normalised(const double* x, State* state, double* net_out, Trace* trace) const {
  std::vector<double> cur(x, x + input_size());
  if (trace) {
    trace->input = cur;
    trace->dense_pre.clear();
    trace->dense_out.clear();
  }
  if (trace) {
    trace->lstm_gates.clear();
    trace->lstm_c.clear();
    trace->lstm_h.clear();
  }
  State local;
  State& st = state ? *state : local;
  if (st.h.size() != model_.lstm.size()) st = make_state();
  for (std::size_t k = 0; k < model_.lstm.size(); ++k) {
    const LstmWeights& l = model_.lstm[k];
    std::vector<double>& h = st.h[k];
    std::vector<double>& c = st.c[k];
    const int H = l.hidden;
    std::vector<double> gates(static_cast<std::size_t>(l.gate_rows())), gh;
    for (int r = 0; r < l.gate_rows(); ++r) {
      double acc = l.b[r];
      for (int i = 0; i < l.in; ++i) acc += l.w_ih[static_cast<std::size_t>(r) * l.in + i] * cur[i];
      if (l.cell == Cell::Gru) {  // the recurrent side stays apart: n multiplies it by r
        double acc_h = l.b_hh[r];
        for (int j = 0; j < H; ++j) acc_h += l.w_hh[static_cast<std::size_t>(r) * H + j] * h[j];
        gh.push_back(acc_h);
      } else {
        for (int j = 0; j < H; ++j) acc += l.w_hh[static_cast<std::size_t>(r) * H + j] * h[j];
      }
      gates[r] = acc;
    }
    if (l.cell == Cell::Gru) {
      // gates: r, z and n pre-activations (n's = W_in x + b_in + r * (W_hn h + b_hn))
      for (int j = 0; j < H; ++j) {
        gates[j] += gh[j];
        gates[H + j] += gh[H + j];
        const double rg = sigmoid(gates[j]), zg = sigmoid(gates[H + j]);
        gates[2 * H + j] += rg * gh[2 * H + j];
        h[j] = (1.0 - zg) * std::tanh(gates[2 * H + j]) + zg * h[j];
      }
    } else {
      for (int j = 0; j < H; ++j) {
        const double ig = sigmoid(gates[j]), fg = sigmoid(gates[H + j]);
        const double gg = std::tanh(gates[2 * H + j]), og = sigmoid(gates[3 * H + j]);
        c[j] = fg * c[j] + ig * gg;
        h[j] = og * std::tanh(c[j]);
      }
    }
    if (trace) {
      trace->lstm_gates.push_back(gates);
      trace->lstm_c.push_back(c);
      trace->lstm_h.push_back(h);
    }
    cur = h;
  }
  for (const DenseWeights& d : model_.dense) {
    std::vector<double> pre(d.out), out(d.out);
    for (int r = 0; r < d.out; ++r) {
      double acc = d.b[r];
      for (int i = 0; i < d.in; ++i) acc += d.w[static_cast<std::size_t>(r) * d.in + i] * cur[i];
      pre[r] = acc;
      out[r] = apply_activation(d.activation, acc);
    }
    if (trace) {
      trace->dense_pre.push_back(pre);
      trace->dense_out.push_back(out);
    }
    cur = std::move(out);
  }
  std::copy(cur.begin(), cur.end(), net_out);
}

void FloatModel::forward(const double* raw, State* state, double* out) const {
  std::vector<double> x(input_size());
  normalise(raw, x.data());
  forward_normalised(x.data(), state, out);
  for (int i = 0; i < output_size(); ++i) out[i] = out[i] * model_.output_scale[i] + model_.output_offset[i];
}

void FloatModel::forward(const float* raw, State* state, float* out) const {
  std::vector<double> in(raw, raw + input_size()), o(output_size());
  forward(in.data(), state, o.data());
  for (int i = 0; i < output_size(); ++i) out[i] = static_cast<float>(o[i]);
}

FloatModel load_float_model(const std::string& spec_path, const std::string& weights_path) {
  const ModelSpec spec = parse_spec(spec_path);
  const TensorFile weights = read_safetensors(weights_path.empty() ? spec.weights_path() : weights_path);
  return FloatModel(resolve_model(spec, weights));
}

}  // namespace quadfx::codegen
