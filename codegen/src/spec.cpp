#include "quadfx/codegen/spec.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "quadfx/codegen/emit_util.hpp"
#include "quadfx/codegen/error.hpp"
#include "quadfx/codegen/json_util.hpp"

namespace quadfx::codegen {

namespace {

using nlohmann::json;

constexpr double kFloatMax = static_cast<double>(std::numeric_limits<float>::max());

std::string folder_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

// The tensor base name of an "index" layer: "<mlp prefix>.<index>" (nn.Sequential), read and written.
std::string indexed_layer_base(const std::string& prefix, int index) {
  return (prefix.empty() ? "" : prefix + ".") + std::to_string(index);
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
    const bool too_big = at(key).is_number_unsigned() && at(key).get<unsigned long long>() > static_cast<unsigned long long>(hi);
    if (too_big || at(key).get<long long>() < lo || at(key).get<long long>() > hi)
      fail(file_, "field '" + path(key) + "' = " + at(key).dump() + " out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(at(key).get<long long>());
  }
  double number(const char* key, double def) const {
    if (!has(key)) return def;
    if (!at(key).is_number()) fail(file_, "field '" + path(key) + "' must be a number");
    const double v = at(key).get<double>();
    if (!(std::fabs(v) <= kFloatMax)) fail(file_, "field '" + path(key) + "' = " + at(key).dump() + " is beyond float range");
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
      if (v.values.size() > (1u << 16)) fail(file_, "field '" + path(key) + "' has too many values");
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
  if (const auto a = activation_from_name(text)) return *a;
  fail(file, "field '" + where + "': unknown activation '" + text + "' (elu, tanh, relu, sigmoid, none)");
}

// "lstm": {...} or "gru": {...}: the same fields for either cell.
LstmSpec parse_recurrent(const std::string& path, const Fields& top, Cell cell) {
  Fields l(path, cell_name(cell), top.at(cell_name(cell)));
  l.allow({"prefix", "hidden_size", "weight_bits", "num_layers", "bias"});
  LstmSpec ls;
  ls.cell = cell;
  ls.prefix = l.str("prefix", false);
  ls.hidden_size = l.integer("hidden_size", false, 0, 1, 4096);
  ls.weight_bits = weight_bits_field(path, l, 0);
  ls.num_layers = l.integer("num_layers", false, 1, 1, 16);
  if (l.has("bias")) {
    const json& b = l.at("bias");
    if (b.is_null() || (b.is_boolean() && !b.get<bool>())) ls.has_bias = false;
    else if (!(b.is_boolean() && b.get<bool>()))
      fail(path, "field '" + l.path("bias") + "' must be null or false (no bias tensors) or true (bias_ih_l<k> + bias_hh_l<k>, the default)");
  }
  return ls;
}

}  // namespace

std::optional<Activation> activation_from_name(const std::string& text) noexcept {
  if (text == "none" || text == "linear" || text == "identity") return Activation::None;
  if (text == "elu") return Activation::Elu;
  if (text == "tanh") return Activation::Tanh;
  if (text == "relu") return Activation::Relu;
  if (text == "sigmoid") return Activation::Sigmoid;
  return std::nullopt;
}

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

const char* cell_name(Cell c) noexcept { return c == Cell::Gru ? "gru" : "lstm"; }
const char* cell_title(Cell c) noexcept { return c == Cell::Gru ? "GRU" : "LSTM"; }

std::string ModelSpec::weights_path() const { return resolve_relative(path, weights); }
std::string ModelSpec::calibration_path() const { return resolve_relative(path, calibration); }

int ResolvedModel::output_size() const noexcept {
  if (!dense.empty()) return dense.back().out;
  return lstm.empty() ? 0 : lstm.back().hidden;
}

InputKind detect_input_kind(const std::string& text, const std::string& path) {
  const json j = parse_json_text(text, path, "file");
  if (!j.is_object()) fail(path, "must be a JSON object (a model spec or a decision table)");
  if (j.contains("com_height_offset_m")) return InputKind::DecisionTable;
  if (j.contains("weights")) return InputKind::ModelSpec;
  fail(path, "neither a model spec (field 'weights') nor a decision table (field 'com_height_offset_m'); "
             "give --kind spec or --kind table to say which");
}

ModelSpec parse_spec_text(const std::string& text, const std::string& path) {
  const json j = parse_json_text(text, path, "spec");
  ModelSpec s;
  s.path = path;
  Fields top(path, "", j);
  top.allow({"name", "weights", "calibration", "input_size", "weight_bits", "headroom", "input", "lstm", "gru", "mlp", "output",
             "comment", "count_saturations", "ignore_tensors"});
  s.name = top.str("name", true);
  s.comment = top.str("comment", false);
  if (!is_cpp_identifier(s.name))
    fail(path, "field 'name' = '" + s.name +
                   "' must be a C++ identifier (letters, digits, _; not a keyword, no '__'): it names the namespace and the files");
  s.weights = top.str("weights", true);
  s.calibration = top.str("calibration", false);
  s.input_size = top.integer("input_size", true, 0, 1, 1 << 16);
  s.weight_bits = weight_bits_field(path, top, 16);
  s.headroom = top.number("headroom", 1.25);
  if (s.headroom < 1.0 || s.headroom > 64.0) fail(path, "field 'headroom' must be in [1, 64]");
  if (top.has("count_saturations")) {
    if (!top.at("count_saturations").is_boolean()) fail(path, "field 'count_saturations' must be true or false");
    s.count_saturations = top.at("count_saturations").get<bool>();
  }

  if (top.has("ignore_tensors")) {
    const json& ig = top.at("ignore_tensors");
    if (!ig.is_array()) fail(path, "field 'ignore_tensors' must be an array of tensor names");
    for (const auto& n : ig) {
      if (!n.is_string() || n.get<std::string>().empty()) fail(path, "field 'ignore_tensors' must hold non-empty tensor names");
      s.ignore_tensors.push_back(n.get<std::string>());
    }
  }

  if (top.has("input")) {
    Fields in(path, "input", top.at("input"));
    in.allow({"mean", "std", "clip"});
    s.input_mean = in.vector("mean");
    s.input_std = in.vector("std");
    s.input_clip = in.number("clip", 0.0);
    if (s.input_clip < 0.0) fail(path, "field 'input.clip' must be >= 0 (0 = no clip)");
  }
  if (top.has("lstm") && top.has("gru")) fail(path, "fields 'lstm' and 'gru' both given: a model has one recurrent stage");
  for (const Cell cell : {Cell::Lstm, Cell::Gru})
    if (top.has(cell_name(cell))) s.lstm = parse_recurrent(path, top, cell);
  if (top.has("mlp")) {
    Fields m(path, "mlp", top.at("mlp"));
    m.allow({"prefix", "layers"});
    const std::string prefix = m.str("prefix", false);
    s.mlp_prefix = prefix;
    if (!m.has("layers") || !m.at("layers").is_array() || m.at("layers").empty())
      fail(path, "field 'mlp.layers' must be a non-empty array");
    if (m.at("layers").size() > 64) fail(path, "field 'mlp.layers' has more than 64 layers");
    int i = 0;
    for (const auto& lj : m.at("layers")) {
      const std::string where = "mlp.layers[" + std::to_string(i++) + "]";
      Fields l(path, where, lj);
      l.allow({"index", "weight", "bias", "activation", "weight_bits", "out"});
      DenseSpec d;
      if (l.has("index")) {
        const int idx = l.integer("index", true, 0, 0, 1 << 20);
        const std::string base = indexed_layer_base(prefix, idx);
        d.index = idx;
        d.weight = base + ".weight";
        d.bias = base + ".bias";
      }
      d.weight = l.str("weight", d.weight.empty(), d.weight);
      if (l.has("bias") && l.at("bias").is_null()) {
        d.has_bias = false;
        d.bias.clear();
      } else {
        if (l.has("bias") && l.at("bias").is_string() && l.at("bias").get<std::string>().empty())
          fail(path, "field '" + where + ".bias' is an empty tensor name (write \"bias\": null for a layer without bias)");
        d.bias = l.str("bias", d.bias.empty(), d.bias);
      }
      if (d.weight.empty()) fail(path, "field '" + where + ".weight' is an empty tensor name");
      d.activation = parse_activation(path, where + ".activation", l.str("activation", false, "none"));
      d.weight_bits = weight_bits_field(path, l, 0);
      d.expect_out = l.integer("out", false, 0, 1, 1 << 16);
      s.mlp.push_back(d);
    }
  }
  if (!s.lstm && s.mlp.empty()) fail(path, "a model needs an 'lstm' stage, an 'mlp' stage or both (or 'gru' for 'lstm')");
  if (top.has("output")) {
    Fields o(path, "output", top.at("output"));
    o.allow({"scale", "offset"});
    s.output_scale = o.vector("scale");
    s.output_offset = o.vector("offset");
  }
  return s;
}

namespace {

json vector_json(const VectorSource& v) {
  if (!v.tensor.empty()) return v.tensor;
  if (v.values.size() == 1) return v.values.front();
  return v.values;
}

}  // namespace

std::string spec_text(const ModelSpec& s) {
  json j;
  j["name"] = s.name;
  if (!s.comment.empty()) j["comment"] = s.comment;
  j["weights"] = s.weights;
  if (!s.calibration.empty()) j["calibration"] = s.calibration;
  j["input_size"] = s.input_size;
  j["weight_bits"] = s.weight_bits;
  j["headroom"] = s.headroom;
  if (s.count_saturations) j["count_saturations"] = true;
  if (!s.ignore_tensors.empty()) j["ignore_tensors"] = s.ignore_tensors;
  if (s.input_mean.present() || s.input_std.present() || s.input_clip > 0.0) {
    json in = json::object();
    if (s.input_mean.present()) in["mean"] = vector_json(s.input_mean);
    if (s.input_std.present()) in["std"] = vector_json(s.input_std);
    if (s.input_clip > 0.0) in["clip"] = s.input_clip;
    j["input"] = in;
  }
  if (s.lstm) {
    const LstmSpec& l = *s.lstm;
    json r = json::object();
    if (!l.prefix.empty()) r["prefix"] = l.prefix;
    if (l.hidden_size > 0) r["hidden_size"] = l.hidden_size;
    if (l.num_layers != 1) r["num_layers"] = l.num_layers;
    if (l.weight_bits != 0) r["weight_bits"] = l.weight_bits;
    if (!l.has_bias) r["bias"] = nullptr;
    j[cell_name(l.cell)] = r;
  }
  if (!s.mlp.empty()) {
    json layers = json::array();
    for (const DenseSpec& d : s.mlp) {
      json l;
      if (d.index >= 0) {  // names written only where they differ from the index's
        const std::string base = indexed_layer_base(s.mlp_prefix, d.index);
        l["index"] = d.index;
        if (d.weight != base + ".weight") l["weight"] = d.weight;
        if (d.has_bias && d.bias != base + ".bias") l["bias"] = d.bias;
      } else {
        l["weight"] = d.weight;
        if (d.has_bias) l["bias"] = d.bias;
      }
      if (!d.has_bias) l["bias"] = nullptr;
      l["activation"] = activation_name(d.activation);
      if (d.weight_bits != 0) l["weight_bits"] = d.weight_bits;
      if (d.expect_out != 0) l["out"] = d.expect_out;
      layers.push_back(l);
    }
    j["mlp"] = {{"layers", layers}};
    if (!s.mlp_prefix.empty()) j["mlp"]["prefix"] = s.mlp_prefix;
  }
  if (s.output_scale.present() || s.output_offset.present()) {
    json o = json::object();
    if (s.output_scale.present()) o["scale"] = vector_json(s.output_scale);
    if (s.output_offset.present()) o["offset"] = vector_json(s.output_offset);
    j["output"] = o;
  }
  std::string text = j.dump(2) + "\n";
  parse_spec_text(text, s.path.empty() ? s.name + ".spec.json" : s.path);  // refuses what codegen would refuse
  return text;
}

void write_spec(const std::string& path, const ModelSpec& spec) {
  ModelSpec s = spec;
  s.path = path;
  write_file_atomic(path, spec_text(s));
}

ModelSpec parse_spec(const std::string& path) {
  const auto bytes = read_file_bytes(path);
  return parse_spec_text(std::string(bytes.begin(), bytes.end()), path);
}


}  // namespace quadfx::codegen
