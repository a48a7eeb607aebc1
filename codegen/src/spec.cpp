#include "quadfx/codegen/spec.hpp"

#include <cctype>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "quadfx/codegen/error.hpp"

namespace quadfx::codegen {

namespace {

using nlohmann::json;

std::string folder_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

std::string resolve_relative(const std::string& spec_path, const std::string& rel) {
  if (rel.empty() || rel[0] == '/') return rel;
  return folder_of(spec_path) + rel;
}

class Fields {
 public:
  Fields(const std::string& file, const std::string& where, const json& obj) : file_(file), where_(where), obj_(obj) {
    if (!obj.is_object()) fail(file_, "field '" + where_ + "' must be an object");
  }
  void allow(std::initializer_list<const char*> keys) const {
    std::set<std::string> ok(keys.begin(), keys.end());
    for (auto it = obj_.begin(); it != obj_.end(); ++it)
      if (!ok.count(it.key())) {
        std::string list;
        for (const auto& k : ok) list += (list.empty() ? "" : ", ") + k;
        fail(file_, "unknown field '" + path(it.key()) + "' (allowed: " + list + ")");
      }
  }
  bool has(const char* key) const { return obj_.contains(key); }
  const json& at(const char* key) const { return obj_.at(key); }
  std::string path(const std::string& key) const { return where_.empty() ? key : where_ + "." + key; }

  std::string str(const char* key, bool required, const std::string& def = "") const {
    if (!has(key)) {
      if (required) fail(file_, "missing field '" + path(key) + "'");
      return def;
    }
    if (!at(key).is_string()) fail(file_, "field '" + path(key) + "' must be a string");
    return at(key).get<std::string>();
  }
  int integer(const char* key, bool required, int def, int lo, int hi) const {
    if (!has(key)) {
      if (required) fail(file_, "missing field '" + path(key) + "'");
      return def;
    }
    if (!at(key).is_number_integer()) fail(file_, "field '" + path(key) + "' must be an integer");
    const auto v = at(key).get<long long>();
    if (v < lo || v > hi)
      fail(file_, "field '" + path(key) + "' = " + std::to_string(v) + " out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(v);
  }
  double number(const char* key, double def) const {
    if (!has(key)) return def;
    if (!at(key).is_number()) fail(file_, "field '" + path(key) + "' must be a number");
    const double v = at(key).get<double>();
    if (!std::isfinite(v)) fail(file_, "field '" + path(key) + "' must be finite");
    return v;
  }
  VectorSource vector(const char* key) const {
    VectorSource v;
    if (!has(key)) return v;
    const json& j = at(key);
    if (j.is_string()) {
      v.tensor = j.get<std::string>();
      if (v.tensor.empty()) fail(file_, "field '" + path(key) + "' names an empty tensor");
    } else if (j.is_number()) {
      v.values.push_back(j.get<double>());
    } else if (j.is_array() && !j.empty()) {
      for (const auto& x : j) {
        if (!x.is_number()) fail(file_, "field '" + path(key) + "' must hold numbers only");
        v.values.push_back(x.get<double>());
      }
    } else {
      fail(file_, "field '" + path(key) + "' must be a tensor name, a number or a non-empty array of numbers");
    }
    return v;
  }

 private:
  const std::string& file_;
  std::string where_;
  const json& obj_;
};

int weight_bits_field(const std::string& file, const Fields& f, int def) {
  if (!f.has("weight_bits")) return def;
  const int bits = f.integer("weight_bits", false, def, 0, 64);
  if (bits != 8 && bits != 16) fail(file, "field '" + f.path("weight_bits") + "' must be 8 or 16, got " + std::to_string(bits));
  return bits;
}

Activation parse_activation(const std::string& file, const std::string& where, const std::string& text) {
  if (text == "none" || text == "linear" || text == "identity") return Activation::None;
  if (text == "elu") return Activation::Elu;
  if (text == "tanh") return Activation::Tanh;
  if (text == "relu") return Activation::Relu;
  if (text == "sigmoid") return Activation::Sigmoid;
  fail(file, "field '" + where + "': unknown activation '" + text + "' (elu, tanh, relu, sigmoid, none)");
}

bool is_identifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  return true;
}

std::vector<double> resolve_vector(const VectorSource& src, const TensorFile& weights, std::size_t n, double identity,
                                   const std::string& spec_path, const std::string& what) {
  if (!src.present()) return std::vector<double>(n, identity);
  std::vector<double> v;
  if (!src.tensor.empty()) {
    const Tensor& t = weights.get(src.tensor);
    if (t.shape.size() != 1 && !(t.shape.size() == 2 && t.shape[0] == 1))
      fail_tensor(weights.path, src.tensor, what + " must be a vector, shape has " + std::to_string(t.shape.size()) + " dimensions");
    v = t.values;
    if (v.size() == 1) v.assign(n, v[0]);
    if (v.size() != n)
      fail_tensor(weights.path, src.tensor, what + " has " + std::to_string(v.size()) + " elements, the model needs " + std::to_string(n));
    return v;
  }
  v = src.values;
  if (v.size() == 1) v.assign(n, v[0]);
  if (v.size() != n)
    fail(spec_path, "field '" + what + "' has " + std::to_string(v.size()) + " values, the model needs " + std::to_string(n));
  return v;
}

}  // namespace

const char* activation_name(Activation a) noexcept {
  switch (a) {
    case Activation::Elu: return "elu";
    case Activation::Tanh: return "tanh";
    case Activation::Relu: return "relu";
    case Activation::Sigmoid: return "sigmoid";
    case Activation::None: break;
  }
  return "none";
}

std::string ModelSpec::weights_path() const { return resolve_relative(path, weights); }
std::string ModelSpec::calibration_path() const { return resolve_relative(path, calibration); }

int ResolvedModel::output_size() const noexcept {
  if (!dense.empty()) return dense.back().out;
  return lstm ? lstm->hidden : 0;
}

ModelSpec parse_spec_text(const std::string& text, const std::string& path) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    fail(path, std::string("spec is not valid JSON: ") + e.what());
  }
  ModelSpec s;
  s.path = path;
  Fields top(path, "", j);
  top.allow({"name", "weights", "calibration", "input_size", "weight_bits", "headroom", "input", "lstm", "mlp", "output", "comment"});
  s.name = top.str("name", true);
  if (!is_identifier(s.name)) fail(path, "field 'name' = '" + s.name + "' must be a C++ identifier (letters, digits, _)");
  s.weights = top.str("weights", true);
  s.calibration = top.str("calibration", false);
  s.input_size = top.integer("input_size", true, 0, 1, 1 << 16);
  s.weight_bits = weight_bits_field(path, top, 16);
  s.headroom = top.number("headroom", 1.25);
  if (s.headroom < 1.0 || s.headroom > 64.0) fail(path, "field 'headroom' must be in [1, 64]");

  if (top.has("input")) {
    Fields in(path, "input", top.at("input"));
    in.allow({"mean", "std", "clip"});
    s.input_mean = in.vector("mean");
    s.input_std = in.vector("std");
    s.input_clip = in.number("clip", 0.0);
    if (s.input_clip < 0.0) fail(path, "field 'input.clip' must be >= 0 (0 = no clip)");
  }
  if (top.has("lstm")) {
    Fields l(path, "lstm", top.at("lstm"));
    l.allow({"prefix", "hidden_size", "weight_bits"});
    LstmSpec ls;
    ls.prefix = l.str("prefix", false);
    ls.hidden_size = l.integer("hidden_size", false, 0, 1, 4096);
    ls.weight_bits = weight_bits_field(path, l, 0);
    s.lstm = ls;
  }
  if (top.has("mlp")) {
    Fields m(path, "mlp", top.at("mlp"));
    m.allow({"prefix", "layers"});
    const std::string prefix = m.str("prefix", false);
    if (!m.has("layers") || !m.at("layers").is_array() || m.at("layers").empty())
      fail(path, "field 'mlp.layers' must be a non-empty array");
    int i = 0;
    for (const auto& lj : m.at("layers")) {
      const std::string where = "mlp.layers[" + std::to_string(i++) + "]";
      Fields l(path, where, lj);
      l.allow({"index", "weight", "bias", "activation", "weight_bits", "out"});
      DenseSpec d;
      if (l.has("index")) {
        const int idx = l.integer("index", true, 0, 0, 1 << 20);
        const std::string base = (prefix.empty() ? "" : prefix + ".") + std::to_string(idx);
        d.weight = base + ".weight";
        d.bias = base + ".bias";
      }
      d.weight = l.str("weight", d.weight.empty(), d.weight);
      d.bias = l.str("bias", d.bias.empty(), d.bias);
      d.activation = parse_activation(path, where + ".activation", l.str("activation", false, "none"));
      d.weight_bits = weight_bits_field(path, l, 0);
      d.expect_out = l.integer("out", false, 0, 1, 1 << 16);
      s.mlp.push_back(d);
    }
  }
  if (!s.lstm && s.mlp.empty()) fail(path, "a model needs an 'lstm' stage, an 'mlp' stage or both");
  if (top.has("output")) {
    Fields o(path, "output", top.at("output"));
    o.allow({"scale", "offset"});
    s.output_scale = o.vector("scale");
    s.output_offset = o.vector("offset");
  }
  return s;
}

ModelSpec parse_spec(const std::string& path) {
  const auto bytes = read_file_bytes(path);
  return parse_spec_text(std::string(bytes.begin(), bytes.end()), path);
}

ResolvedModel resolve_model(const ModelSpec& spec, const TensorFile& weights) {
  ResolvedModel m;
  m.spec = spec;
  m.weights_path = weights.path;
  const std::string& wp = weights.path;
  int width = spec.input_size;

  if (spec.lstm) {
    const LstmSpec& ls = *spec.lstm;
    LstmWeights l;
    l.prefix = ls.prefix;
    l.weight_bits = ls.weight_bits ? ls.weight_bits : spec.weight_bits;
    const std::string n_ih = ls.tensor("weight_ih_l0"), n_hh = ls.tensor("weight_hh_l0");
    const std::string n_bih = ls.tensor("bias_ih_l0"), n_bhh = ls.tensor("bias_hh_l0");
    const Tensor& w_ih = weights.get(n_ih);
    if (w_ih.shape.size() != 2 || w_ih.shape[0] % 4 != 0 || w_ih.shape[0] == 0)
      fail_tensor(wp, n_ih, "shape must be [4*hidden, input]");
    const int hidden = static_cast<int>(w_ih.shape[0] / 4);
    if (ls.hidden_size && ls.hidden_size != hidden)
      fail_tensor(wp, n_ih, "shape [" + std::to_string(w_ih.shape[0]) + ", " + std::to_string(w_ih.shape[1]) +
                                "] does not match the spec's lstm.hidden_size " + std::to_string(ls.hidden_size) +
                                " (expected " + std::to_string(4 * ls.hidden_size) + " rows)");
    if (w_ih.shape[1] != width)
      fail_tensor(wp, n_ih, "has " + std::to_string(w_ih.shape[1]) + " input columns, the spec's input_size is " + std::to_string(width));
    const Tensor& w_hh = weights.get(n_hh);
    if (w_hh.shape != std::vector<std::int64_t>{4 * hidden, hidden})
      fail_tensor(wp, n_hh, "shape must be [" + std::to_string(4 * hidden) + ", " + std::to_string(hidden) + "]");
    const Tensor& b_ih = weights.get(n_bih);
    const Tensor& b_hh = weights.get(n_bhh);
    if (b_ih.shape != std::vector<std::int64_t>{4 * hidden}) fail_tensor(wp, n_bih, "shape must be [" + std::to_string(4 * hidden) + "]");
    if (b_hh.shape != std::vector<std::int64_t>{4 * hidden}) fail_tensor(wp, n_bhh, "shape must be [" + std::to_string(4 * hidden) + "]");
    l.in = width;
    l.hidden = hidden;
    l.w_ih = w_ih.values;
    l.w_hh = w_hh.values;
    l.b.resize(4 * hidden);
    for (int i = 0; i < 4 * hidden; ++i) l.b[i] = b_ih.values[i] + b_hh.values[i];
    m.lstm = l;
    width = hidden;
  }
  int li = 0;
  for (const DenseSpec& ds : spec.mlp) {
    const Tensor& w = weights.get(ds.weight);
    if (w.shape.size() != 2) fail_tensor(wp, ds.weight, "shape must be [out, in] (2-D)");
    if (w.shape[1] != width)
      fail_tensor(wp, ds.weight, "shape [" + std::to_string(w.shape[0]) + ", " + std::to_string(w.shape[1]) + "] does not chain: " +
                                     (li == 0 && !spec.lstm ? std::string("the spec's input_size is ") : std::string("the previous stage outputs ")) +
                                     std::to_string(width));
    if (ds.expect_out && w.shape[0] != ds.expect_out)
      fail_tensor(wp, ds.weight, "has " + std::to_string(w.shape[0]) + " output rows, the spec says out = " + std::to_string(ds.expect_out));
    const Tensor& b = weights.get(ds.bias);
    if (b.shape != std::vector<std::int64_t>{w.shape[0]}) fail_tensor(wp, ds.bias, "shape must be [" + std::to_string(w.shape[0]) + "]");
    DenseWeights d;
    d.in = width;
    d.out = static_cast<int>(w.shape[0]);
    d.w = w.values;
    d.b = b.values;
    d.activation = ds.activation;
    d.weight_bits = ds.weight_bits ? ds.weight_bits : spec.weight_bits;
    d.weight_name = ds.weight;
    d.bias_name = ds.bias;
    m.dense.push_back(d);
    width = d.out;
    ++li;
  }
  m.input_mean = resolve_vector(spec.input_mean, weights, spec.input_size, 0.0, spec.path, "input.mean");
  m.input_std = resolve_vector(spec.input_std, weights, spec.input_size, 1.0, spec.path, "input.std");
  for (std::size_t i = 0; i < m.input_std.size(); ++i)
    if (!(m.input_std[i] > 0.0))
      fail(spec.input_std.tensor.empty() ? spec.path : wp,
           (spec.input_std.tensor.empty() ? std::string("field 'input.std'") : "tensor '" + spec.input_std.tensor + "'") +
               ": element " + std::to_string(i) + " must be > 0");
  m.output_scale = resolve_vector(spec.output_scale, weights, m.output_size(), 1.0, spec.path, "output.scale");
  m.output_offset = resolve_vector(spec.output_offset, weights, m.output_size(), 0.0, spec.path, "output.offset");
  return m;
}

}  // namespace quadfx::codegen
