// resolve_model: a parsed spec against its safetensors file (tensor names, shapes, finite
// values) into the ResolvedModel codegen quantizes and emits.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "quadfx/codegen/emit_util.hpp"
#include "quadfx/codegen/error.hpp"
#include "quadfx/codegen/spec.hpp"

namespace quadfx::codegen {

namespace {

constexpr double kFloatMax = static_cast<double>(std::numeric_limits<float>::max());

// Reads the tensors a spec names: records every use (for the unused-tensor check and the
// report's dtype line) and checks every value is a finite float (the generated code and its
// constants are float/int16; a double beyond float range would become `inff` or an infinite
// requantisation factor).
class Loader {
 public:
  Loader(const TensorFile& file, ResolvedModel& m) : file_(file), m_(m) {}
  const Tensor& get(const std::string& name) {
    const Tensor& t = file_.get(name);
    if (std::find(m_.used_tensors.begin(), m_.used_tensors.end(), name) == m_.used_tensors.end()) {
      m_.used_tensors.push_back(name);
      ++m_.dtypes[dtype_name(t.dtype)];
      for (std::size_t i = 0; i < t.values.size(); ++i)
        if (!(std::fabs(t.values[i]) <= kFloatMax))
          fail_tensor(file_.path, name, "element " + std::to_string(i) + " (" + num_text(t.values[i]) +
                                            ") is beyond float range (|v| <= 3.4e38): the generated code computes in float");
    }
    return t;
  }
  const std::string& path() const { return file_.path; }

 private:
  const TensorFile& file_;
  ResolvedModel& m_;
};

std::string shape_text(const std::vector<std::int64_t>& shape) {
  std::string o = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) o += (i ? ", " : "") + std::to_string(shape[i]);
  return o + "]";
}

std::vector<double> resolve_vector(const VectorSource& src, Loader& weights, std::size_t n, double identity,
                                   const std::string& spec_path, const std::string& what) {
  if (!src.present()) return std::vector<double>(n, identity);
  std::vector<double> v;
  if (!src.tensor.empty()) {
    const Tensor& t = weights.get(src.tensor);
    if (t.shape.size() != 1 && !(t.shape.size() == 2 && t.shape[0] == 1))
      fail_tensor(weights.path(), src.tensor, what + " must be a vector, shape has " + std::to_string(t.shape.size()) + " dimensions");
    v = t.values;
    if (v.size() == 1) v.assign(n, v[0]);
    if (v.size() != n)
      fail_tensor(weights.path(), src.tensor, what + " has " + std::to_string(v.size()) + " elements, the model needs " + std::to_string(n));
    return v;
  }
  v = src.values;
  for (double x : v)
    if (!(std::fabs(x) <= kFloatMax)) fail(spec_path, "field '" + what + "' holds " + num_text(x) + ", beyond float range");
  if (v.size() == 1) v.assign(n, v[0]);
  if (v.size() != n)
    fail(spec_path, "field '" + what + "' has " + std::to_string(v.size()) + " values, the model needs " + std::to_string(n));
  return v;
}

}  // namespace

ResolvedModel resolve_model(const ModelSpec& spec, const TensorFile& weights) {
  ResolvedModel m;
  m.spec = spec;
  m.weights_path = weights.path;
  Loader load(weights, m);
  const std::string& wp = weights.path;
  int width = spec.input_size;

  if (spec.lstm) {
    const LstmSpec& ls = *spec.lstm;
    const int G = cell_gates(ls.cell);
    const std::string title = cell_title(ls.cell);
    for (int layer = 0; layer < ls.num_layers; ++layer) {
      LstmWeights l;
      l.cell = ls.cell;
      l.prefix = ls.prefix;
      l.layer = layer;
      l.has_bias = ls.has_bias;
      l.weight_bits = ls.weight_bits ? ls.weight_bits : spec.weight_bits;
      const std::string n_ih = l.tensor("weight_ih"), n_hh = l.tensor("weight_hh");
      const Tensor& w_ih = load.get(n_ih);
      if (w_ih.shape.size() != 2 || w_ih.shape[0] % G != 0 || w_ih.shape[0] == 0 || w_ih.shape[1] == 0)
        fail_tensor(wp, n_ih, "shape " + shape_text(w_ih.shape) + " must be [" + std::to_string(G) + "*hidden, input] with both non-zero (" +
                                  title + ")");
      const int hidden = static_cast<int>(w_ih.shape[0] / G);
      if (hidden > 4096) fail_tensor(wp, n_ih, "hidden size " + std::to_string(hidden) + " exceeds 4096");
      if (ls.hidden_size && ls.hidden_size != hidden)
        fail_tensor(wp, n_ih, "shape " + shape_text(w_ih.shape) + " does not match the spec's " + cell_name(ls.cell) + ".hidden_size " +
                                  std::to_string(ls.hidden_size) + " (expected " + std::to_string(G * ls.hidden_size) + " rows)");
      if (w_ih.shape[1] != width)
        fail_tensor(wp, n_ih, "has " + std::to_string(w_ih.shape[1]) + " input columns, " +
                                  (layer == 0 ? std::string("the spec's input_size is ") : "layer " + std::to_string(layer - 1) + " outputs ") +
                                  std::to_string(width));
      const Tensor& w_hh = load.get(n_hh);
      if (w_hh.shape != std::vector<std::int64_t>{G * hidden, hidden})
        fail_tensor(wp, n_hh, "shape must be [" + std::to_string(G * hidden) + ", " + std::to_string(hidden) + "]");
      l.in = width;
      l.hidden = hidden;
      l.w_ih = w_ih.values;
      l.w_hh = w_hh.values;
      l.b.assign(static_cast<std::size_t>(G * hidden), 0.0);
      if (ls.cell == Cell::Gru) l.b_hh.assign(static_cast<std::size_t>(G * hidden), 0.0);
      if (ls.has_bias) {
        for (const std::string& n : {l.tensor("bias_ih"), l.tensor("bias_hh")}) {
          const Tensor& b = load.get(n);
          if (b.shape != std::vector<std::int64_t>{G * hidden}) fail_tensor(wp, n, "shape must be [" + std::to_string(G * hidden) + "]");
          // GRU: b_hn stays on the recurrent side (n = tanh(W_in x + b_in + r * (W_hn h + b_hn))).
          const bool recurrent_side = ls.cell == Cell::Gru && n == l.tensor("bias_hh");
          for (int i = 0; i < G * hidden; ++i) (recurrent_side && i >= 2 * hidden ? l.b_hh : l.b)[i] += b.values[i];
        }
      } else {
        for (const std::string& n : {l.tensor("bias_ih"), l.tensor("bias_hh")})
          if (weights.has(n))
            fail_tensor(wp, n, "present but the spec says " + std::string(cell_name(ls.cell)) + ".bias = null (remove the field to use the bias)");
      }
      m.lstm.push_back(l);
      width = hidden;
    }
    LstmWeights probe;
    probe.prefix = ls.prefix;
    probe.layer = ls.num_layers;
    if (weights.has(probe.tensor("weight_ih")))
      fail_tensor(wp, probe.tensor("weight_ih"),
                  "the file has more " + title + " layers than the spec's " + cell_name(ls.cell) + ".num_layers = " +
                      std::to_string(ls.num_layers) + " (set num_layers to the number of _l<k> layers)");
  }
  int li = 0;
  for (const DenseSpec& ds : spec.mlp) {
    const Tensor& w = load.get(ds.weight);
    if (w.shape.size() != 2) fail_tensor(wp, ds.weight, "shape " + shape_text(w.shape) + " must be [out, in] (2-D)");
    if (w.shape[0] == 0 || w.shape[0] > (1 << 16))
      fail_tensor(wp, ds.weight, "shape " + shape_text(w.shape) + ": a layer needs 1 to 65536 output rows");
    if (w.shape[1] != width)
      fail_tensor(wp, ds.weight, "shape " + shape_text(w.shape) + " does not chain: " +
                                     (li == 0 && !spec.lstm ? std::string("the spec's input_size is ") : std::string("the previous stage outputs ")) +
                                     std::to_string(width));
    if (ds.expect_out && w.shape[0] != ds.expect_out)
      fail_tensor(wp, ds.weight, "has " + std::to_string(w.shape[0]) + " output rows, the spec says out = " + std::to_string(ds.expect_out));
    DenseWeights d;
    d.in = width;
    d.out = static_cast<int>(w.shape[0]);
    d.w = w.values;
    d.b.assign(static_cast<std::size_t>(d.out), 0.0);
    if (ds.has_bias) {
      const Tensor& b = load.get(ds.bias);
      if (b.shape != std::vector<std::int64_t>{w.shape[0]}) fail_tensor(wp, ds.bias, "shape must be [" + std::to_string(w.shape[0]) + "]");
      d.b = b.values;
    }
    d.activation = ds.activation;
    d.weight_bits = ds.weight_bits ? ds.weight_bits : spec.weight_bits;
    d.weight_name = ds.weight;
    d.bias_name = ds.bias;
    m.dense.push_back(d);
    width = d.out;
    ++li;
  }
  m.input_mean = resolve_vector(spec.input_mean, load, spec.input_size, 0.0, spec.path, "input.mean");
  m.input_std = resolve_vector(spec.input_std, load, spec.input_size, 1.0, spec.path, "input.std");
  for (std::size_t i = 0; i < m.input_std.size(); ++i)
    if (!(m.input_std[i] > 0.0) || !(1.0 / m.input_std[i] <= kFloatMax))
      fail(spec.input_std.tensor.empty() ? spec.path : wp,
           (spec.input_std.tensor.empty() ? std::string("field 'input.std'") : "tensor '" + spec.input_std.tensor + "'") +
               ": element " + std::to_string(i) + " = " + num_text(m.input_std[i]) + " must be > 0 with 1/std within float range");
  m.output_scale = resolve_vector(spec.output_scale, load, m.output_size(), 1.0, spec.path, "output.scale");
  m.output_offset = resolve_vector(spec.output_offset, load, m.output_size(), 0.0, spec.path, "output.offset");
  // An ignore_tensors entry is a tensor name, or "<prefix>.*" for every tensor under a prefix
  // (e.g. "critic.*" of an actor-critic checkpoint); each must match something.
  auto matches = [](const std::string& pattern, const std::string& n) {
    if (pattern.size() >= 2 && pattern.compare(pattern.size() - 2, 2, ".*") == 0)
      return n.compare(0, pattern.size() - 1, pattern, 0, pattern.size() - 1) == 0;
    return pattern == n;
  };
  for (const auto& p : spec.ignore_tensors) {
    bool any = false;
    for (const auto& kv : weights.tensors) any = any || matches(p, kv.first);
    if (!any) fail(spec.path, "field 'ignore_tensors' names '" + p + "', which matches no tensor of " + wp);
  }
  for (const auto& kv : weights.tensors) {
    const std::string& n = kv.first;
    if (std::find(m.used_tensors.begin(), m.used_tensors.end(), n) != m.used_tensors.end()) continue;
    bool ignored = n == "std" || n == "action_std" || n == "log_std";  // training-only action noise
    for (const auto& p : spec.ignore_tensors) ignored = ignored || matches(p, n);
    (ignored ? m.ignored_tensors : m.unused_tensors).push_back(n);
  }
  return m;
}

}  // namespace quadfx::codegen
