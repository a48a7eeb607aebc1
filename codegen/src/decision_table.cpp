#include "quadfx/codegen/decision_table.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "quadfx/codegen/emit_util.hpp"
#include "quadfx/codegen/error.hpp"
#include "quadfx/codegen/json_util.hpp"
#include "quadfx/codegen/safetensors.hpp"

namespace quadfx::codegen {

namespace {

using nlohmann::json;

// Axes (friction, m/s) and offsets (m) of a real table are small; anything beyond this is a
// broken file (and would overflow the float interpolation or the float literals).
constexpr double kMaxMagnitude = 1e6;

bool in_range(const json& x) { return x.is_number() && std::fabs(x.get<double>()) <= kMaxMagnitude; }

std::vector<double> read_axis(const json& j, const char* key, const std::string& path) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() < 2)
    fail(path, std::string("field '") + key + "' must be an array of at least 2 numbers");
  std::vector<double> axis;
  for (const auto& x : j[key]) {
    if (!in_range(x)) fail(path, std::string("field '") + key + "' must hold numbers within +-1e6, got " + x.dump());
    axis.push_back(x.get<double>());
  }
  for (std::size_t i = 1; i < axis.size(); ++i)
    if (!(axis[i] > axis[i - 1])) fail(path, std::string("field '") + key + "' must be strictly increasing (entry " + std::to_string(i) + ")");
  return axis;
}

// Index of the cell [i, i+1] holding x (clamped) and the fraction within it.
void locate(const std::vector<double>& axis, double x, std::size_t& i, double& t) {
  if (x <= axis.front()) { i = 0; t = 0.0; return; }
  if (x >= axis.back()) { i = axis.size() - 2; t = 1.0; return; }
  i = 0;
  while (x > axis[i + 1]) ++i;
  t = (x - axis[i]) / (axis[i + 1] - axis[i]);
}

}  // namespace

double DecisionTable::lookup(double friction, double speed_mps) const {
  std::size_t i, j;
  double tf, ts;
  locate(friction_axis, friction, i, tf);
  locate(speed_axis_mps, speed_mps, j, ts);
  // (1 - t) v0 + t v1: exactly v0 at t = 0 and v1 at t = 1 (also with FMA contraction).
  const double a = (1.0 - ts) * offset_m[i][j] + ts * offset_m[i][j + 1];
  const double b = (1.0 - ts) * offset_m[i + 1][j] + ts * offset_m[i + 1][j + 1];
  return (1.0 - tf) * a + tf * b;
}

DecisionTable parse_decision_table_text(const std::string& text, const std::string& path) {
  const json j = parse_json_text(text, path, "file");
  if (!j.is_object()) fail(path, "must be a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const auto& k = it.key();
    if (k != "name" && k != "comment" && k != "friction_axis" && k != "speed_axis_mps" && k != "com_height_offset_m")
      fail(path, "unknown field '" + k + "' (allowed: name, comment, friction_axis, speed_axis_mps, com_height_offset_m)");
  }
  DecisionTable t;
  t.path = path;
  if (j.contains("name")) {
    if (!j["name"].is_string()) fail(path, "field 'name' must be a string");
    t.name = j["name"].get<std::string>();
    if (!is_cpp_identifier(t.name))
      fail(path, "field 'name' = '" + t.name +
                     "' must be a C++ identifier (letters, digits, _; not a keyword, no '__'): it names the namespace and the file");
  }
  if (j.contains("comment")) {
    if (!j["comment"].is_string()) fail(path, "field 'comment' must be a string");
    t.comment = j["comment"].get<std::string>();
  }
  t.friction_axis = read_axis(j, "friction_axis", path);
  t.speed_axis_mps = read_axis(j, "speed_axis_mps", path);
  const char* key = "com_height_offset_m";
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != t.friction_axis.size())
    fail(path, "field 'com_height_offset_m' must have one row per friction_axis entry (" + std::to_string(t.friction_axis.size()) + ")");
  std::size_t r = 0;
  for (const auto& row : j[key]) {
    if (!row.is_array() || row.size() != t.speed_axis_mps.size())
      fail(path, "field 'com_height_offset_m' row " + std::to_string(r) + " must have one value per speed_axis_mps entry (" +
                     std::to_string(t.speed_axis_mps.size()) + ")");
    std::vector<double> vals;
    for (const auto& x : row) {
      if (!in_range(x))
        fail(path, "field 'com_height_offset_m' row " + std::to_string(r) + " must hold numbers within +-1e6, got " + x.dump());
      vals.push_back(x.get<double>());
    }
    t.offset_m.push_back(vals);
    ++r;
  }
  return t;
}

DecisionTable parse_decision_table(const std::string& path) {
  const auto bytes = read_file_bytes(path);
  return parse_decision_table_text(std::string(bytes.begin(), bytes.end()), path);
}

std::string emit_decision_table_header(const DecisionTable& t, const std::string& input_digest) {
  const std::size_t nf = t.friction_axis.size(), ns = t.speed_axis_mps.size();
  std::string o = banner(std::vector<std::pair<std::string, std::string>>{{"decision table", input_digest}});
  o += "// CoM height offset (m) from (friction estimate, commanded planar speed in m/s): both inputs\n"
       "// are clamped to the axes, then interpolated bilinearly. No heap, no exceptions.\n";
  if (!t.comment.empty()) o += "// Table note: " + comment_safe(t.comment) + "\n";
  o += "#pragma once\n\nnamespace quadfx::weights::" + t.name + " {\n\n";
  o += "inline constexpr int kNumFriction = " + std::to_string(nf) + ";\n";
  o += "inline constexpr int kNumSpeed = " + std::to_string(ns) + ";\n";
  o += "inline constexpr float kFrictionAxis[kNumFriction] = {" + float_list(t.friction_axis) + "};\n";
  o += "inline constexpr float kSpeedAxisMps[kNumSpeed] = {" + float_list(t.speed_axis_mps) + "};\n";
  o += "inline constexpr float kComHeightOffsetM[kNumFriction][kNumSpeed] = {\n";
  for (const auto& row : t.offset_m) o += "    {" + float_list(row) + "},\n";
  o += "};\n\n";
  o += "namespace detail {\n"
       "/// Cell index i (axis[i] <= x <= axis[i+1]) and fraction t in [0, 1], x clamped to the axis.\n"
       "template <int N>\n"
       "constexpr void locate(const float (&axis)[N], float x, int& i, float& t) noexcept {\n"
       "  static_assert(N >= 2, \"an axis needs two points\");\n"
       "  if (!(x > axis[0])) { i = 0; t = 0.0f; return; }  // also catches NaN\n"
       "  if (x >= axis[N - 1]) { i = N - 2; t = 1.0f; return; }\n"
       "  i = 0;\n"
       "  while (i + 2 < N && x > axis[i + 1]) ++i;  // i + 2 < N: bounded for the compiler too\n"
       "  t = (x - axis[i]) / (axis[i + 1] - axis[i]);\n"
       "}\n"
       "}  // namespace detail\n\n"
       "/// CoM height offset in metres (<= 0 lowers the body) for a friction estimate and a\n"
       "/// commanded planar speed |v_cmd| in m/s. Clamped to the table's axes, bilinear inside.\n"
       "constexpr float com_height_offset_m(float friction, float speed_mps) noexcept {\n"
       "  int i = 0, j = 0;\n"
       "  float tf = 0.0f, ts = 0.0f;\n"
       "  detail::locate(kFrictionAxis, friction, i, tf);\n"
       "  detail::locate(kSpeedAxisMps, speed_mps, j, ts);\n"
       "  // (1 - t) v0 + t v1: exactly the table's value on grid points (t is 0 or 1 there), also\n"
       "  // when the compiler contracts to FMA (the Cortex-M targets); v0 + (v1 - v0) t is not.\n"
       "  const float a = (1.0f - ts) * kComHeightOffsetM[i][j] + ts * kComHeightOffsetM[i][j + 1];\n"
       "  const float b = (1.0f - ts) * kComHeightOffsetM[i + 1][j] + ts * kComHeightOffsetM[i + 1][j + 1];\n"
       "  return (1.0f - tf) * a + tf * b;\n"
       "}\n\n";
  o += "}  // namespace quadfx::weights::" + t.name + "\n";
  return o;
}

}  // namespace quadfx::codegen
