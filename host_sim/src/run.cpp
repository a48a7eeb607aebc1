#include "quadfx/sim/run.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "quadfx/fw/command_limits.hpp"

namespace quadfx::sim {

const char* gait_name(fw::Gait gait) noexcept {
  switch (gait) {
    case fw::Gait::Pronk: return "pronk";
    case fw::Gait::Trot: return "trot";
    case fw::Gait::Pace: return "pace";
    case fw::Gait::Bound: return "bound";
  }
  return "?";
}

bool parse_gait(const std::string& text, fw::Gait& out) noexcept {
  for (int g = 0; g < fw::kNumGaits; ++g) {
    if (text == gait_name(static_cast<fw::Gait>(g))) {
      out = static_cast<fw::Gait>(g);
      return true;
    }
  }
  return false;
}

std::string validate(const RunConfig& c) {
  std::ostringstream err;
  const std::string world = validate(c.world);
  if (!world.empty()) err << world << "; ";
  if (!(c.seconds > 0.0) || c.seconds > 3600.0) err << "duration must be in (0, 3600] s (got " << c.seconds << "); ";
  // The board's command table (quadfx/fw/command_limits.hpp): the same ranges it clamps to.
  const fw::Commands& k = c.commands;
  const fw::CommandTable& L = fw::kCommandLimits;
  const auto range = [&err](const char* what, const char* unit, float x, const fw::CommandRange& r) {
    if (!r.contains(x)) err << what << " must be in " << r.min << " .. " << r.max << unit << " (got " << x << "); ";
  };
  range("gait frequency", " Hz", k.freq_hz, L.freq_hz);
  range("duty", "", k.duty, L.duty);
  range("vx", " m/s", k.vx_mps, L.vx_mps);
  range("vy", " m/s", k.vy_mps, L.vy_mps);
  range("wz", " rad/s", k.wz_rad_s, L.wz_rad_s);
  range("CoM height offset", " m", k.com_height_offset_m, L.com_height_offset_m);
  if (c.controller_options.com_height_offset_m)
    range("CoM height offset", " m", *c.controller_options.com_height_offset_m, L.com_height_offset_m);
  range("swing height", " m", k.swing_height_m, L.swing_height_m);
  range("pitch", " rad", k.pitch_rad, L.pitch_rad);
  if (!(c.metrics.skip_s >= 0.0 && std::isfinite(c.metrics.skip_s))) err << "evaluation skip must be >= 0 s; ";
  std::string s = err.str();
  if (s.size() >= 2) s.resize(s.size() - 2);
  return s;
}

// run_episode, EpisodeRecorder: episode.cpp.

double typed_decimal(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", static_cast<double>(v));
  return std::strtod(buf, nullptr);
}

nlohmann::json friction_patches_json(const WorldConfig& w) {
  nlohmann::json patches = nlohmann::json::array();
  for (const FrictionPatch& p : w.patches) {
    patches.push_back({{"x_min_m", typed_decimal(p.x_min_m)},
                       {"x_max_m", typed_decimal(p.x_max_m)},
                       {"ground_mu", typed_decimal(p.mu)},
                       {"effective_mu", typed_decimal(combine_mu(w.combine, p.mu))}});
  }
  return patches;
}

nlohmann::json friction_switches_json(const WorldConfig& w) {
  nlohmann::json switches = nlohmann::json::array();
  for (const FrictionSwitch& f : w.switches) {
    switches.push_back({{"t_s", f.t_s}, {"ground_mu", typed_decimal(f.mu)},
                        {"effective_mu", typed_decimal(combine_mu(w.combine, f.mu))}});
  }
  return switches;
}

namespace {
double r6(float v) { return typed_decimal(v); }
}  // namespace

nlohmann::json summary_json(const RunConfig& c, const RunResult& r) {
  const Summary& s = r.summary;
  nlohmann::json j;
  j["controller"] = c.controller;
  j["gait"] = gait_name(c.commands.gait);
  j["commands"] = {{"vx_mps", r6(c.commands.vx_mps)},
                   {"vy_mps", r6(c.commands.vy_mps)},
                   {"wz_rad_s", r6(c.commands.wz_rad_s)},
                   {"freq_hz", r6(c.commands.freq_hz)},
                   {"duty", r6(c.commands.duty)},
                   {"com_height_offset_m", r6(c.controller_options.com_height_offset_m.value_or(c.commands.com_height_offset_m))},
                   {"swing_height_m", r6(c.commands.swing_height_m)}};
  // speed_mps: the mean forward velocity in the base's heading (yaw-aligned) frame; a robot that
  // turns away keeps it while its world-frame progress falls (progress_pct, heading_drift_deg).
  j["speed_mps"] = s.speed_mps;
  j["vx_error_rms_mps"] = s.vx_error_rms_mps;
  j["vy_error_rms_mps"] = s.vy_error_rms_mps;
  j["yaw_rate_error_rms_rad_s"] = s.yaw_rate_error_rms_rad_s;
  j["slip_cm_mean"] = s.slip_cm_mean;
  j["slip_cm_std"] = s.slip_cm_std;
  j["slip_path_cm_mean"] = s.slip_path_cm_mean;
  j["slip_path_cm_std"] = s.slip_path_cm_std;
  j["stances"] = s.stances;
  j["com_height_change_m"] = s.com_height_change_m;
  j["base_height_mean_m"] = s.base_height_mean_m;
  j["base_height_commanded_m"] = s.base_height_commanded_m;
  j["base_height_error_m"] = s.base_height_error_m;
  j["progress_m"] = s.progress_m;
  j["commanded_distance_m"] = s.commanded_distance_m;
  j["progress_pct"] = s.commanded_distance_m > 0.0 ? nlohmann::json(s.progress_pct) : nlohmann::json(nullptr);
  j["lateral_drift_m"] = s.lateral_drift_m;
  j["heading_drift_deg"] = s.heading_drift_deg;
  j["heading_drift_abs_deg"] = s.heading_drift_abs_deg;
  j["yaw_rate_mean_rad_s"] = s.yaw_rate_mean_rad_s;
  j["roll_rms_deg"] = s.roll_rms_deg;
  j["roll_abs_max_deg"] = s.roll_abs_max_deg;
  j["pitch_rms_deg"] = s.pitch_rms_deg;
  j["pitch_abs_max_deg"] = s.pitch_abs_max_deg;
  j["nominal_base_height_m"] = r6(r.nominal_height_m);
  j["contact_agreement"] = s.contact_agreement;
  j["touchdown_lag_mean_ms"] = s.touchdowns > 0 ? nlohmann::json(s.touchdown_lag_mean_ms) : nlohmann::json(nullptr);
  j["touchdown_lag_p95_ms"] = s.touchdowns > 0 ? nlohmann::json(s.touchdown_lag_p95_ms) : nlohmann::json(nullptr);
  j["touchdown_lag_abs_p95_ms"] = s.touchdowns > 0 ? nlohmann::json(s.touchdown_lag_abs_p95_ms) : nlohmann::json(nullptr);
  j["touchdowns"] = s.touchdowns;
  {  // per foot, FL FR RL RR (null: no touchdown of that foot)
    nlohmann::json feet = nlohmann::json::array();
    for (std::size_t f = 0; f < s.touchdowns_foot.size(); ++f) {
      feet.push_back(s.touchdowns_foot[f] > 0 ? nlohmann::json(s.touchdown_lag_foot_mean_ms[f]) : nlohmann::json(nullptr));
    }
    j["touchdown_lag_foot_mean_ms"] = feet;
    j["touchdowns_foot"] = s.touchdowns_foot;
    j["touchdown_lag_worst_foot_ms"] = s.touchdowns > 0 ? nlohmann::json(s.touchdown_lag_worst_foot_ms()) : nlohmann::json(nullptr);
  }
  j["float_inference"] = r.float_inference;
  // The decision layer's figures (fw::Telemetry over the window); the CoM offset the adaptive
  // controller commands is the one its decision layer chose, so its mean is com_height_change_m.
  if (r.estimates_friction) {
    j["friction_estimate_mean"] = s.friction_estimate_mean;
    j["friction_estimate_last"] = s.friction_estimate_last;
    j["decision_com_height_offset_m_mean"] = s.com_height_change_m;
  } else {
    j["friction_estimate_mean"] = nullptr;
    j["friction_estimate_last"] = nullptr;
    j["decision_com_height_offset_m_mean"] = nullptr;
  }
  j["falls"] = s.falls;
  if (s.first_fall_s >= 0.0) {
    j["first_fall_s"] = s.first_fall_s;
  } else {
    j["first_fall_s"] = nullptr;
  }
  j["effective_mu"] = r6(r.effective_mu_start);
  j["ground_mu"] = r6(c.world.mu);
  j["foot_mu"] = r6(kFootMaterialMu);
  j["combine"] = to_string(c.world.combine);
  j["patches"] = friction_patches_json(c.world);
  j["switches"] = friction_switches_json(c.world);
  j["seconds"] = c.seconds;
  j["simulated_s"] = r.simulated_s;
  j["evaluated_s"] = s.evaluated_s;
  j["skip_s"] = c.metrics.skip_s;
  j["seed"] = c.world.seed;
  j["dt_s"] = r6(c.world.dt_s);
  j["substeps"] = c.world.substeps;
  j["physics_steps"] = r.physics_steps;
  j["wall_s"] = r.wall_s;
  j["real_time_factor"] = r.wall_s > 0.0 ? r.simulated_s / r.wall_s : 0.0;
  // A run that ended (a fall, or --seconds) before the evaluation window opened has no window:
  // its figures are the whole run's start-up transient, and the table says "no metrics".
  j["evaluation_window_reached"] = s.window_reached;
  return j;
}

std::string summary_text(const nlohmann::json& summary) {
  static const char* const kLead[] = {"progress_pct",   "heading_drift_deg",    "lateral_drift_m",
                                      "progress_m",     "commanded_distance_m", "heading_drift_abs_deg",
                                      "evaluation_window_reached", "falls"};
  nlohmann::ordered_json out = nlohmann::ordered_json::object();
  for (const char* k : kLead) {
    if (summary.contains(k)) out[k] = summary[k];
  }
  for (auto it = summary.begin(); it != summary.end(); ++it) {
    if (!out.contains(it.key())) out[it.key()] = it.value();
  }
  return out.dump(2) + "\n";
}

std::string format_summary_table(const RunConfig& c, const RunResult& r) {
  const Summary& s = r.summary;
  char fall_note[64] = "";
  if (s.falls > 0) std::snprintf(fall_note, sizeof fall_note, " (first at %.3f s)", s.first_fall_s);
  char estimate[128] = "none (the controller does not estimate it)";
  if (r.estimates_friction) {
    std::snprintf(estimate, sizeof estimate, "mean %.3f, last %.3f; decision layer CoM offset %.4f m mean",
                  s.friction_estimate_mean, s.friction_estimate_last, s.com_height_change_m);
  }
  char header[512];
  std::snprintf(header, sizeof header,
                "quadfx-sim run: controller %s, gait %s, vx %.2f vy %.2f wz %.2f, f %.2f Hz\n"
                "  floor            ground mu %.3f, combine %s, effective mu %.3f%s\n"
                "  simulated        %.2f s (%llu physics steps, %.1fx real time), evaluated %.2f s\n",
                c.controller.c_str(), gait_name(c.commands.gait), c.commands.vx_mps, c.commands.vy_mps,
                c.commands.wz_rad_s, c.commands.freq_hz, c.world.mu, to_string(c.world.combine), r.effective_mu_start,
                c.world.patches.empty() && c.world.switches.empty() ? "" : " at start (patches/switches below in summary.json)",
                r.simulated_s, static_cast<unsigned long long>(r.physics_steps),
                r.wall_s > 0 ? r.simulated_s / r.wall_s : 0.0, s.evaluated_s);
  if (!s.window_reached) {
    char buf[1024];
    std::snprintf(buf, sizeof buf,
                  "%s  no metrics       the run ended at %.2f s, before the evaluation window opened at %.2f s "
                  "(--skip)\n  falls            %d%s\n",
                  header, r.simulated_s, c.metrics.skip_s, s.falls, fall_note);
    return buf;
  }
  char touchdown[320] = "no touchdowns in the window";
  if (s.touchdowns > 0) {
    std::string feet;  // each foot's mean: a pair landing early and a pair late cancel in the mean of all four
    for (std::size_t f = 0; f < s.touchdowns_foot.size(); ++f) {
      char one[32];
      if (s.touchdowns_foot[f] > 0) {
        std::snprintf(one, sizeof one, " %s %+.1f", kFootNames[f], s.touchdown_lag_foot_mean_ms[f]);
      } else {
        std::snprintf(one, sizeof one, " %s -", kFootNames[f]);
      }
      feet += one;
    }
    std::snprintf(touchdown, sizeof touchdown,
                  "mean %.1f ms, 95th percentile %.0f ms after the schedule's, 95 %% within %.0f ms (%llu); by foot%s",
                  s.touchdown_lag_mean_ms, s.touchdown_lag_p95_ms, s.touchdown_lag_abs_p95_ms,
                  static_cast<unsigned long long>(s.touchdowns), feet.c_str());
  }
  char buf[4096];
  std::snprintf(
      buf, sizeof buf,
      "%s"
      "  world frame      progress %.2f m of %.2f m commanded (%.1f%%), heading drift %.1f deg, lateral drift %.2f m\n"
      "  speed            %.3f m/s along the base's heading (commanded %.3f)\n"
      "  tracking rms     vx %.3f m/s, vy %.3f m/s, yaw rate %.3f rad/s\n"
      "  foot slip        %.3f +- %.3f cm per stance (%llu stances; path %.3f +- %.3f cm)\n"
      "  CoM height       change %.4f m commanded, base %.4f m mean against %.4f m commanded (error %+.4f; nominal %.3f)\n"
      "  body attitude    roll %.1f deg rms (at most %.1f), pitch %.1f deg rms (at most %.1f)\n"
      "  contact agree    %.3f\n"
      "  touchdown lag    %s\n"
      "  float inference  %s\n"
      "  friction est     %s\n"
      "  falls            %d%s\n",
      header, s.progress_m, s.commanded_distance_m, s.progress_pct, s.heading_drift_deg, s.lateral_drift_m,
      s.speed_mps, c.commands.vx_mps, s.vx_error_rms_mps, s.vy_error_rms_mps, s.yaw_rate_error_rms_rad_s,
      s.slip_cm_mean, s.slip_cm_std, static_cast<unsigned long long>(s.stances),
      s.slip_path_cm_mean, s.slip_path_cm_std, s.com_height_change_m, s.base_height_mean_m,
      s.base_height_commanded_m, s.base_height_error_m, r.nominal_height_m,
      s.roll_rms_deg, s.roll_abs_max_deg, s.pitch_rms_deg, s.pitch_abs_max_deg,
      s.contact_agreement, touchdown, r.float_inference ? "yes" : "no", estimate,
      s.falls, fall_note);
  return buf;
}

void write_file_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp);
    out << text;
    out.flush();
    if (!out) throw std::runtime_error("write failed: " + tmp);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot rename " + tmp + " to " + path);
  }
}

std::string timeseries_csv(const RunResult& r) {
  std::string out;
  out.reserve(r.series.size() * 400 + 512);
  out += "t_s,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad,vx_mps,vy_mps,vz_mps,wz_rad_s,com_height_offset_m,"
         "effective_mu,friction_estimate,collisions";
  for (const char* f : {"phase", "desired_contact", "normal_force_n", "contact", "stance_slip_cm"}) {
    for (const char* foot : kFootNames) {
      out += ',';
      out += f;
      out += '_';
      out += foot;
    }
  }
  out += ",odometry_vx_mps,odometry_vy_mps\n";
  // std::to_chars with a format and a precision writes what printf writes in the "C" locale
  // ("%.4f", "%.6g"), without printf's format parsing: the same bytes, several times faster.
  char buf[64];
  auto put = [&](double v, std::chars_format format, int precision) {
    const std::to_chars_result res = std::to_chars(buf, buf + sizeof buf, v, format, precision);
    out.append(buf, res.ptr);
  };
  for (const TimeRecord& t : r.series) {
    put(t.t_s, std::chars_format::fixed, 4);
    auto num = [&](double v) {
      out += ',';
      put(v, std::chars_format::general, 6);
    };
    for (float v : t.base_pos_m) num(v);
    for (float v : t.rpy_rad) num(v);
    for (float v : t.vel_yaw_mps) num(v);
    num(t.wz_rad_s);
    num(t.com_height_offset_m);
    num(t.effective_mu);
    num(t.friction_estimate);
    num(t.collisions);
    for (float v : t.foot_phase) num(v);
    for (float v : t.desired_contact) num(v);
    for (float v : t.normal_force_n) num(v);
    for (float v : t.normal_force_n) num(v > 1.0f ? 1 : 0);
    for (float v : t.stance_slip_cm) num(v);
    for (float v : t.odometry_v_mps) num(v);
    out += '\n';
  }
  return out;
}

std::vector<double> split_colon_numbers(const std::string& text, const std::string& what, std::size_t n) {
  std::vector<double> out;
  std::size_t pos = 0;
  for (;;) {
    const std::size_t next = text.find(':', pos);
    const std::string part = text.substr(pos, next == std::string::npos ? std::string::npos : next - pos);
    try {
      std::size_t used = 0;
      out.push_back(std::stod(part, &used));
      if (used != part.size()) throw std::invalid_argument(part);
    } catch (const std::exception&) {
      throw std::invalid_argument(what + " '" + text + "': '" + part + "' is not a number");
    }
    if (next == std::string::npos) break;
    pos = next + 1;
  }
  if (out.size() != n)
    throw std::invalid_argument(what + " '" + text + "': expected " + std::to_string(n) + " numbers separated by ':'");
  return out;
}

}  // namespace quadfx::sim
