#include "quadfx/codegen/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "quadfx/codegen/emit_util.hpp"

namespace quadfx::codegen {

namespace {

using nlohmann::ordered_json;

std::string fmt(double v, const char* f = "%.4g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// Rounded to 6 significant digits so the JSON text does not depend on the last bits of libm.
double r6(double v) {
  if (v == 0.0 || !std::isfinite(v)) return v;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return std::strtod(buf, nullptr);
}

std::string range_text(const Range& r) { return r.empty ? "-" : "[" + fmt(r.min) + ", " + fmt(r.max) + "]"; }
std::string format_range(int frac) { return "+-" + fmt(std::ldexp(1.0, 15 - frac)); }

ordered_json range_json(const Range& r) { return r.empty ? ordered_json(nullptr) : ordered_json::array({r6(r.min), r6(r.max)}); }

struct Row {
  std::string layer, kind, tensors, formats, act;
  int bits;
  std::size_t bytes, macs;
  std::string ranges;
};

std::string lstm_row_name(const QuantModel& q, std::size_t k) {
  const std::string base = cell_name(q.lstm[k].cell);
  return q.lstm.size() == 1 ? base : base + std::to_string(k);
}

std::string saturation_text(const Evaluation& e, std::size_t stage) {
  if (stage >= e.saturation.size() || e.saturation[stage].total == 0) return "-";
  const auto& s = e.saturation[stage];
  return std::to_string(s.saturated) + " / " + std::to_string(s.total);
}

}  // namespace

Evaluation evaluate(const FloatModel& fm, const QuantModel& q, const Calibration& calib, std::size_t golden_steps) {
  const ResolvedModel& m = fm.model();
  Evaluation e;
  const int n_out = q.output_size;
  e.max_abs.assign(n_out, 0.0);
  e.rms.assign(n_out, 0.0);
  e.float_out.assign(n_out, Range{});
  IntRunner runner(q);
  std::vector<float> raw_f(q.input_size), out_q_f(n_out);
  std::vector<std::int16_t> in_q(q.input_size), out_q(n_out);
  std::vector<double> out_f(n_out);
  bool first = true;
  for (const auto& seq : calib.sequences) {
    FloatModel::State st = fm.make_state();
    runner.reset();
    ++e.sequences;
    for (const auto& raw : seq) {
      for (int i = 0; i < q.input_size; ++i) raw_f[i] = static_cast<float>(raw[i]);
      std::vector<double> raw_d(raw_f.begin(), raw_f.end());
      fm.forward(raw_d.data(), &st, out_f.data());
      const std::uint32_t in_rails = quantize_input(m, q.input_frac, raw_f.data(), in_q.data());
      runner.forward(in_q.data(), out_q.data());
      dequantize_output(m, q.output_frac(), out_q.data(), out_q_f.data());
      for (int o = 0; o < n_out; ++o) {
        const double err = static_cast<double>(out_q_f[o]) - out_f[o];
        e.max_abs[o] = std::max(e.max_abs[o], std::fabs(err));
        e.rms[o] += err * err;
        e.float_out[o].add(out_f[o]);
      }
      ++e.samples;
      if ((first || q.lstm.empty()) && e.golden_raw.size() < golden_steps) {
        e.golden_raw.push_back(raw_f);
        e.golden_in_q.push_back(in_q);
        e.golden_out_q.push_back(out_q);
        e.golden_out.push_back(out_q_f);
        e.golden_float.push_back(out_f);
        e.golden_saturations.push_back(in_rails + runner.last_call_saturations());
      }
    }
    first = false;
  }
  for (auto& v : e.rms) v = std::sqrt(v / static_cast<double>(e.samples ? e.samples : 1));
  e.saturation = runner.saturation();
  return e;
}

namespace {

std::vector<Row> rows_of(const QuantModel& q) {
  std::vector<Row> rows;
  for (std::size_t k = 0; k < q.lstm.size(); ++k) {
    const auto& l = q.lstm[k];
    const std::string p = l.prefix.empty() ? "" : l.prefix + ".", sfx = "_l" + std::to_string(l.layer);
    const bool gru = l.cell == Cell::Gru;
    rows.push_back({lstm_row_name(q, k), cell_title(l.cell) + (" " + std::to_string(l.in)) + "->" + std::to_string(l.hidden),
                    p + "weight_ih" + sfx + ", " + p + "weight_hh" + sfx +
                        (l.has_bias ? ", " + p + "bias_ih" + sfx + " + " + p + "bias_hh" + sfx : std::string(", no bias")),
                    "x " + q_name(l.in_frac) + ", gates " + q_name(l.gate_frac) + ", h Q0.15" + (gru ? std::string() : ", c " + q_name(l.cell_frac)),
                    "sigmoid/tanh", l.w_ih.bits, l.weight_bytes(), l.macs(),
                    "gates " + range_text(l.gate_range) + " (fmt " + format_range(l.gate_frac) + "), " +
                        (gru ? std::string() : "c " + range_text(l.c_range) + " (fmt " + format_range(l.cell_frac) + "), ") +
                        "h " + range_text(l.h_range)});
  }
  for (std::size_t i = 0; i < q.dense.size(); ++i) {
    const auto& d = q.dense[i];
    rows.push_back({"layer" + std::to_string(i), "dense " + std::to_string(d.in) + "->" + std::to_string(d.out),
                    d.weight_name + ", " + (d.bias_name.empty() ? std::string("no bias") : d.bias_name),
                    q_name(d.in_frac) + " -> " + q_name(d.pre_frac) + " -> " + q_name(d.out_frac), activation_name(d.activation), d.w.bits,
                    d.weight_bytes(), d.macs(),
                    "pre " + range_text(d.pre_range) + " (fmt " + format_range(d.pre_frac) + "), out " + range_text(d.out_range)});
  }
  return rows;
}

}  // namespace

std::string report_markdown(const QuantModel& q, const ResolvedModel& m, const Evaluation& e, const EmitInputs& in) {
  std::string o = "<!-- generated by quadfx-codegen v" + std::string(kCodegenVersion) + " -- do not edit -->\n";
  o += "# Model `" + q.name + "`: fixed-point report\n\n";
  for (const auto& kv : in.digests) o += "- " + kv.first + ": `" + kv.second + "`\n";
  std::size_t bytes = 0, macs = 0;
  for (const auto& r : rows_of(q)) {
    bytes += r.bytes;
    macs += r.macs;
  }
  const double in_sat = std::ldexp(1.0, 15 - q.input_frac);
  o += "- input: " + std::to_string(q.input_size) + " values, normalised then " + q_name(q.input_frac) + ", saturating at +-" +
       fmt(in_sat) + " (calibrated range " + range_text(q.input_range) +
       (m.spec.input_clip > 0 ? ", spec clip +-" + fmt(m.spec.input_clip) : std::string(", no clip")) + ")";
  if (m.spec.input_clip > in_sat || !(m.spec.input_clip > 0))
    o += ": normalised inputs beyond +-" + fmt(in_sat) + " saturate at the format's limit, " +
         (m.spec.input_clip > 0 ? "before the clip" : std::string("there is no clip")) +
         (m.spec.count_saturations ? " (counted by Model::saturations())" : " (set \"count_saturations\": true to count them at run time)");
  o += "\n";
  o += "- output: " + std::to_string(q.output_size) + " values in " + q_name(q.output_frac()) + ", then y = out * scale + offset\n";
  o += "- headroom " + fmt(m.spec.headroom) + ", weights + bias + requant " + std::to_string(bytes) + " bytes, " + std::to_string(macs) +
       " MACs per call\n";
  o += "- calibration: " + std::to_string(e.samples) + " steps in " + std::to_string(e.sequences) + " sequence(s)" +
       (q.lstm.empty() ? " (independent rows)" : " (recurrent state reset at each sequence start)") + "\n";
  std::string dt;
  for (const auto& kv : m.dtypes) dt += (dt.empty() ? "" : ", ") + std::to_string(kv.second) + " x " + kv.first;
  o += "- weights file dtypes: " + dt + " (converted exactly to double, then quantised)\n";
  std::string unused;
  for (const auto& n : m.unused_tensors) unused += (unused.empty() ? "" : ", ") + std::string("`") + n + "`";
  std::string ignored;
  for (const auto& n : m.ignored_tensors) ignored += (ignored.empty() ? "" : ", ") + std::string("`") + n + "`";
  o += "- unused tensors of the weights file: " + (unused.empty() ? std::string("none") : unused) +
       (ignored.empty() ? std::string() : "; ignored on purpose: " + ignored) + "\n\n";
  o += "## Layers\n\n| layer | kind | weight bits | weight bytes | MACs | formats (in -> pre -> out) | activation | calibrated float ranges | "
       "saturated int16 pre-activations | tensors |\n";
  o += "|---|---|---|---|---|---|---|---|---|---|\n";
  std::size_t stage = 0;
  for (const auto& r : rows_of(q))
    o += "| " + r.layer + " | " + r.kind + " | " + std::to_string(r.bits) + " | " + std::to_string(r.bytes) + " | " + std::to_string(r.macs) +
         " | " + r.formats + " | " + r.act + " | " + r.ranges + " | " + saturation_text(e, stage++) + " | " + r.tensors + " |\n";
  const bool gru = !q.lstm.empty() && q.lstm[0].cell == Cell::Gru;
  o += std::string("\nSaturation counts the calibration-set pre-activations (") + (gru ? "GRU: r, z and n pre-activations" : "LSTM: gate sums") +
       ") that hit the int16\n"
       "rails; before tanh/sigmoid (Q3.12, +-8) that is harmless, elsewhere raise `headroom`.\n";
  if (std::any_of(q.lstm.begin(), q.lstm.end(), [](const QuantLstm& l) { return l.gate_frac > 12; }))
    o += "An LSTM layer whose gates are narrower than Q3.12 (`fmt` above, from its calibrated range) saturates them\n"
         "before the activations' own limits: there, too, saturation means raise `headroom`.\n";
  o += "\n## Fixed point vs float over the calibration set\n\n";
  o += "Fixed point = the generated float wrapper (normalise, quantise, integer kernels, dequantise,\nscale); float = the float model "
       "(double) on the same weights. Units of the scaled output.\n\n";
  o += "| output | float range | max abs error | RMS error |\n|---|---|---|---|\n";
  double worst = 0.0, worst_rms = 0.0;
  for (int i = 0; i < q.output_size; ++i) {
    o += "| " + std::to_string(i) + " | " + range_text(e.float_out[i]) + " | " + fmt(e.max_abs[i], "%.3e") + " | " + fmt(e.rms[i], "%.3e") + " |\n";
    worst = std::max(worst, e.max_abs[i]);
    worst_rms = std::max(worst_rms, e.rms[i]);
  }
  o += "\nWorst output: max abs error " + fmt(worst, "%.3e") + ", RMS " + fmt(worst_rms, "%.3e") + ".\n";
  return o;
}

std::string report_json(const QuantModel& q, const ResolvedModel& m, const Evaluation& e, const EmitInputs& in) {
  ordered_json j;
  j["generator"] = std::string("generated by quadfx-codegen v") + kCodegenVersion + " -- do not edit";
  j["model"] = q.name;
  ordered_json inputs = ordered_json::object();
  for (const auto& kv : in.digests) inputs[kv.first] = kv.second;
  j["inputs"] = inputs;
  j["input_size"] = q.input_size;
  j["output_size"] = q.output_size;
  j["input_format"] = q_name(q.input_frac);
  j["input_frac_bits"] = q.input_frac;
  j["input_range"] = range_json(q.input_range);
  j["input_saturation"] = std::ldexp(1.0, 15 - q.input_frac);
  if (m.spec.input_clip > 0) j["input_clip"] = m.spec.input_clip;
  if (!m.unused_tensors.empty()) j["unused_tensors"] = m.unused_tensors;
  if (!m.ignored_tensors.empty()) j["ignored_tensors"] = m.ignored_tensors;
  j["output_format"] = q_name(q.output_frac());
  j["output_frac_bits"] = q.output_frac();
  j["headroom"] = m.spec.headroom;
  ordered_json layers = ordered_json::array();
  std::size_t bytes = 0, macs = 0;
  for (std::size_t k = 0; k < q.lstm.size(); ++k) {
    const auto& l = q.lstm[k];
    layers.push_back({{"name", lstm_row_name(q, k)}, {"kind", cell_name(l.cell)}, {"in", l.in}, {"hidden", l.hidden}, {"weight_bits", l.w_ih.bits},
                      {"weight_bytes", l.weight_bytes()}, {"macs", l.macs()}, {"input_format", q_name(l.in_frac)},
                      {"gate_format", q_name(l.gate_frac)}, {"cell_format", q_name(l.cell_frac)}, {"hidden_format", "Q0.15"},
                      {"weight_absmax", r6(std::max(l.w_ih.absmax, l.w_hh.absmax))}, {"gate_range", range_json(l.gate_range)},
                      {"c_range", range_json(l.c_range)}, {"h_range", range_json(l.h_range)},
                      {"saturated", e.saturation[k].saturated}, {"saturation_samples", e.saturation[k].total}});
    if (q.lstm.size() > 1) layers.back()["layer"] = l.layer;
    if (l.cell == Cell::Gru) {  // no cell state
      layers.back().erase("cell_format");
      layers.back().erase("c_range");
    }
    if (!l.has_bias) layers.back()["bias"] = nullptr;
    bytes += l.weight_bytes();
    macs += l.macs();
  }
  for (std::size_t i = 0; i < q.dense.size(); ++i) {
    const auto& d = q.dense[i];
    layers.push_back({{"name", "layer" + std::to_string(i)}, {"kind", "dense"}, {"weight", d.weight_name}, {"bias", d.bias_name},
                      {"in", d.in}, {"out", d.out}, {"activation", activation_name(d.activation)}, {"weight_bits", d.w.bits},
                      {"weight_bytes", d.weight_bytes()}, {"macs", d.macs()}, {"input_format", q_name(d.in_frac)},
                      {"pre_activation_format", q_name(d.pre_frac)}, {"output_format", q_name(d.out_frac)},
                      {"weight_absmax", r6(d.w.absmax)}, {"pre_activation_range", range_json(d.pre_range)},
                      {"output_range", range_json(d.out_range)},
                      {"saturated", e.saturation[q.lstm.size() + i].saturated},
                      {"saturation_samples", e.saturation[q.lstm.size() + i].total}});
    if (d.bias_name.empty()) layers.back()["bias"] = nullptr;
    bytes += d.weight_bytes();
    macs += d.macs();
  }
  j["layers"] = layers;
  j["weight_bytes"] = bytes;
  j["macs"] = macs;
  ordered_json err;
  err["samples"] = e.samples;
  err["sequences"] = e.sequences;
  ordered_json ma = ordered_json::array(), rm = ordered_json::array();
  double worst = 0.0, worst_rms = 0.0;
  for (int i = 0; i < q.output_size; ++i) {
    ma.push_back(r6(e.max_abs[i]));
    rm.push_back(r6(e.rms[i]));
    worst = std::max(worst, e.max_abs[i]);
    worst_rms = std::max(worst_rms, e.rms[i]);
  }
  err["max_abs"] = ma;
  err["rms"] = rm;
  err["max_abs_worst"] = r6(worst);
  err["rms_worst"] = r6(worst_rms);
  j["error"] = err;
  ordered_json g;
  g["comment"] = "first steps of the first calibration sequence from reset: raw input, integer input, integer output";
  g["raw_input"] = e.golden_raw;
  g["input_q"] = e.golden_in_q;
  g["output_q"] = e.golden_out_q;
  j["golden"] = g;
  return j.dump(1) + "\n";
}

std::string emit_golden_header(const QuantModel& q, const Evaluation& e, const EmitInputs& in) {
  std::string o = banner(in.digests, in.comment);
  o += "// Golden vectors of model '" + q.name + "': the first " + std::to_string(e.golden_raw.size()) +
       " steps of the first calibration sequence" +
       (!q.lstm.empty() ? std::string(" (consecutive ") + cell_title(q.lstm[0].cell) + " steps from reset)" : std::string()) +
       ".\n// kInputQ = Model::quantize_input(kRawInput), kOutputQ = Model::forward(kInputQ), as computed by\n"
       "// quadfx-codegen's integer runner; the compiled model must reproduce them bit for bit.\n";
  o += "#pragma once\n\n#include <cstdint>\n\nnamespace quadfx::weights::" + q.name + "::golden {\n\n";
  o += "inline constexpr int kSteps = " + std::to_string(e.golden_raw.size()) + ";\n";
  o += std::string("inline constexpr bool kSequential = ") + (!q.lstm.empty() ? "true" : "false") + ";\n";
  o += "inline constexpr float kRawInput[kSteps][" + std::to_string(q.input_size) + "] = {\n";
  for (const auto& row : e.golden_raw) o += "    {" + float_list(std::vector<double>(row.begin(), row.end())) + "},\n";
  o += "};\n";
  auto ints = [&](const char* name, const std::vector<std::vector<std::int16_t>>& rows, int width) {
    std::string s = "inline constexpr std::int16_t " + std::string(name) + "[kSteps][" + std::to_string(width) + "] = {\n";
    for (const auto& row : rows) {
      std::string line;
      for (std::size_t i = 0; i < row.size(); ++i) line += (i ? ", " : "") + std::to_string(row[i]);
      s += "    {" + line + "},\n";
    }
    return s + "};\n";
  };
  o += ints("kInputQ", e.golden_in_q, q.input_size);
  o += ints("kOutputQ", e.golden_out_q, q.output_size);
  if (q.count_saturations) {
    std::vector<long long> sat(e.golden_saturations.begin(), e.golden_saturations.end());
    o += "/// Model::saturations() after forward_float(kRawInput[k]).\ninline constexpr std::uint32_t kSaturations[kSteps] = {\n" +
         int_list(sat) + "\n};\n";
  }
  o += "\n}  // namespace quadfx::weights::" + q.name + "::golden\n";
  return o;
}

}  // namespace quadfx::codegen
