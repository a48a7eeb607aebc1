// Decision table: CoM height offset from (friction estimate, commanded speed).
//
// weights/decision_table.json:
//   { "name": "decision_table",
//     "friction_axis":   [mu_0 < mu_1 < ...],            // estimated friction coefficient
//     "speed_axis_mps":  [v_0 < v_1 < ...],              // commanded planar speed, m/s
//     "com_height_offset_m": [[...], ...] }              // [friction][speed], metres
// The generated lookup clamps both inputs to the axes and interpolates bilinearly.
#pragma once

#include <string>
#include <vector>

namespace quadfx::codegen {

struct DecisionTable {
  std::string path;
  std::string name = "decision_table";
  std::string comment;
  std::vector<double> friction_axis;
  std::vector<double> speed_axis_mps;
  std::vector<std::vector<double>> offset_m;  // [friction][speed]

  /// Bilinear lookup with clamping: what the generated code computes (in double here).
  double lookup(double friction, double speed_mps) const;
};

DecisionTable parse_decision_table(const std::string& path);
DecisionTable parse_decision_table_text(const std::string& text, const std::string& path);

/// The generated header (one file: constexpr arrays + noexcept lookup).
std::string emit_decision_table_header(const DecisionTable& table, const std::string& input_digest);

}  // namespace quadfx::codegen
