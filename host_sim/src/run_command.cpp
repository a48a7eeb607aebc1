// quadfx-sim run (and a sweep cell's row): the options shared with bench and the cells,
// one episode or several seeds pooled, the outputs.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "quadfx/fw/adaptive_controller.hpp"
#include "quadfx/sim/controllers.hpp"
#include "quadfx/sim/replay.hpp"
#include "sim_commands.hpp"
#include "sweep.hpp"

namespace quadfx::sim::tool {

void add_common(CLI::App& app, CommonOptions& o) {
  namespace qs = quadfx::sim;
  auto& c = o.cfg;
  app.add_option("--controller", o.controller, "controller: " + qs::controller_names())->capture_default_str();
  qs::add_run_options(app, c, o.shared, qs::kCommandOptions);
  app.add_flag("--float", c.controller_options.float_inference, "learned controllers: float inference instead of fixed point");
  app.add_option("--weights", c.controller_options.weights_dir, "learned controllers: weights folder");
  app.add_option("--contact", o.contact,
                 "desired contact schedule: tanh or binary (default: a policy's trained one, from its safetensors "
                 "metadata; tanh for reference); a policy trained on the other is refused")
      ->check(CLI::IsMember({"tanh", "binary"}));
  app.add_option("--estimate-tau", c.controller_options.estimate_filter_tau_s,
                 "adaptive: low-pass time constant of the friction estimate, s (0: the network's raw output; "
                 "default: the firmware's, " + std::to_string(quadfx::fw::AdaptiveConfig{}.estimate_filter_tau_s).substr(0, 4) + ")");
  app.add_option("--command-accel", c.controller_options.command_accel_mps2,
                 "learned controllers: rate limit of the velocity command, m/s^2 (0: steps; default: the firmware's, " +
                     std::to_string(quadfx::fw::PolicyConfig{}.command_accel_mps2).substr(0, 4) + ")");
  app.add_option("--heading-gain", c.controller_options.heading_gain,
                 "learned controllers: heading hold, (rad/s) of yaw-rate command per rad of heading error against the "
                 "integrated yaw-rate command (0: off; default: the firmware's, " +
                     std::to_string(quadfx::fw::PolicyConfig{}.heading_gain).substr(0, 4) + ")");
  app.add_option("--position-gain", c.controller_options.position_gain,
                 "learned controllers: position hold, (m/s) of velocity command per m of the commanded velocity "
                 "integrated against the leg odometry (0: off; default: the firmware's, " +
                     std::to_string(quadfx::fw::PolicyConfig{}.position_gain).substr(0, 4) + ")");
  app.add_option("--position-along-max", c.controller_options.position_v_max_along_mps,
                 "learned controllers: the position hold's correction along the commanded path, at most this, m/s "
                 "(across it: " +
                     std::to_string(quadfx::fw::PolicyConfig{}.position_v_max_mps).substr(0, 4) +
                     "; default: the firmware's, " +
                     std::to_string(quadfx::fw::PolicyConfig{}.position_v_max_along_mps).substr(0, 4) + ")");
  app.add_option("--odometry-load-floor", c.controller_options.odometry_load_floor_n,
                 "learned controllers: load floor of the leg odometry, N: a stance foot counts with its normal force "
                 "above it, from the joint torques (0: the contact schedule alone; default: the firmware's, " +
                     std::to_string(quadfx::fw::ReferenceGains{}.odometry_load_floor_n).substr(0, 4) + ")");
  app.add_flag("--odometry-load-loops", c.controller_options.odometry_load_loops,
               "learned controllers: the load floor weighs the reference gait's loops and the estimator input too "
               "(default: only the odometry the position hold integrates; the loops keep the schedule's)");
  qs::add_run_options(app, c, o.shared, qs::kFloorOptions);
  app.add_option("--dt", c.world.dt_s, "control period and physics step, s")->capture_default_str();
  qs::add_run_options(app, c, o.shared, qs::kPhysicsOptions);
  app.add_flag("!--no-joint-limits", c.world.joint_limits, "leave out the joint-limit constraints (faster; PD only)");
  qs::add_run_options(app, c, o.shared, qs::kSensorActuatorOptions);
}

// Turns the parsed options into the config; throws std::invalid_argument with the reason.
void finish_common(CommonOptions& o) {
  o.cfg.controller = o.controller;
  quadfx::sim::finish_run_options(o.shared, o.cfg);
  if (!o.contact.empty()) {
    quadfx::fw::ContactMode mode{};
    quadfx::fw::parse_contact_mode(o.contact.c_str(), &mode);  // CLI::IsMember checked the name
    o.cfg.controller_options.contact = mode;
  }
  quadfx::sim::contact_schedule(o.cfg.controller, o.cfg.controller_options);  // throws a mismatch
  bool known = false;
  for (const auto& e : quadfx::sim::controller_registry()) known = known || e.name == o.cfg.controller;
  if (!known) quadfx::sim::make_controller(o.cfg.controller, o.cfg.controller_options);  // throws the reason
}

// The contact schedule the run's controller uses, for summaries ("tanh", "binary"; null: none).
nlohmann::json contact_field(const CommonOptions& o) {
  const auto mode = quadfx::sim::contact_schedule(o.cfg.controller, o.cfg.controller_options);
  return mode ? nlohmann::json(quadfx::fw::contact_mode_name(*mode)) : nlohmann::json(nullptr);
}

// A sweep cell (sweep.hpp) is the argument list of one `run` with one seed and no outputs:
// these options, parsed exactly as `run` parses them.
void parse_cell(const std::vector<std::string>& args, CommonOptions& o) {
  CLI::App app{"quadfx-sim sweep cell"};
  add_common(app, o);
  quadfx::sim::add_run_options(app, o.cfg, o.shared, quadfx::sim::kEpisodeOptions);
  quadfx::sim::add_run_options(app, o.cfg, o.shared, quadfx::sim::kFallOptions);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
  try {
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    throw std::invalid_argument(e.what());
  }
  finish_common(o);
}

// One sweep row: the summary without the wall-clock fields (the same bytes wherever the cell
// ran), with the contact schedule and the weights folder, and the command that makes it.
nlohmann::json make_row(const std::vector<std::string>& args, const CommonOptions& o, const quadfx::sim::RunResult& r) {
  namespace sw = quadfx::sim::sweep;
  nlohmann::json s = quadfx::sim::summary_json(o.cfg, r);
  s.erase("wall_s");
  s.erase("real_time_factor");
  s["contact"] = contact_field(o);
  const std::string& w = o.cfg.controller_options.weights_dir;
  s["weights"] = w.empty() ? nlohmann::json(nullptr) : nlohmann::json(w);
  std::string id;
  for (const std::string& a : args) id += (id.empty() ? "" : " ") + a;
  return {{"cell", id}, {"command", sw::command_line(sw::self_exe(), args)}, {"summary", s}};
}

// `run ... --row`: the cell's row on one line (what a job of `sweep --emit-jobs` prints).
int cmd_run_row(CommonOptions& o, const std::vector<std::string>& args, bool other_outputs, int seeds) {
  if (other_outputs || seeds != 1) throw std::invalid_argument("--row prints one row: no --seeds, --out, --plot or --json");
  finish_common(o);
  o.cfg.record = false;
  const nlohmann::json row = make_row(args, o, quadfx::sim::run_episode(o.cfg));
  std::cout << row.dump() << "\n";
  return 0;
}

namespace {

// True when runs with different seeds differ (the seed draws motor strength and sensor noise).
bool randomised(const quadfx::sim::Randomisation& r) {
  return r.motor_strength_max > r.motor_strength_min || r.gyro_noise_rad_s > 0.0f || r.gravity_noise > 0.0f ||
         r.joint_pos_noise_rad > 0.0f || r.joint_vel_noise_rad_s > 0.0f;
}

}  // namespace

int cmd_run(CommonOptions& o, const std::string& out_dir, bool plot, const quadfx::sim::PlotOptions& plot_options,
            bool json, int seeds) {
  finish_common(o);
  if (plot && out_dir.empty()) throw std::invalid_argument("--plot needs --out DIR");
  if (o.cfg.replay_fps > 0.0 && out_dir.empty()) throw std::invalid_argument("--replay needs --out DIR");
  if (o.cfg.replay_fps > 0.0) quadfx::sim::replay_stride(o.cfg.replay_fps, o.cfg.world.dt_s);  // throws a bad rate
  if (seeds < 1 || seeds > 1000) throw std::invalid_argument("--seeds must be 1 .. 1000 (got " + std::to_string(seeds) + ")");
  if (seeds > 1 && !randomised(o.cfg.world.randomisation)) {
    std::cerr << "quadfx-sim run: --seeds " << seeds << " without randomisation: the " << seeds
              << " runs are identical (the simulator is deterministic); add --motor-strength MIN:MAX or sensor noise "
                 "(--gyro-noise ...) to make them differ\n";
  }
  if (!out_dir.empty()) std::filesystem::create_directories(out_dir);
  o.cfg.record = !out_dir.empty();
  // The first seed is the one written as a time series and plotted.
  quadfx::sim::RunResult r = quadfx::sim::run_episode(o.cfg);
  nlohmann::json summary = quadfx::sim::summary_json(o.cfg, r);
  if (seeds > 1) {
    std::vector<quadfx::sim::Summary> runs{r.summary};
    nlohmann::json per_seed = nlohmann::json::array();
    auto note = [&](std::uint64_t seed, const quadfx::sim::Summary& s) {
      per_seed.push_back({{"seed", seed}, {"speed_mps", s.speed_mps}, {"slip_cm_mean", s.slip_cm_mean},
                          {"slip_cm_std", s.slip_cm_std}, {"stances", s.stances}, {"falls", s.falls},
                          {"contact_agreement", s.contact_agreement}, {"progress_pct", s.progress_pct},
                          {"lateral_drift_m", s.lateral_drift_m}, {"heading_drift_deg", s.heading_drift_deg},
                          {"yaw_rate_error_rms_rad_s", s.yaw_rate_error_rms_rad_s},
                          {"yaw_rate_mean_rad_s", s.yaw_rate_mean_rad_s},
                          {"base_height_mean_m", s.base_height_mean_m},
                          {"friction_estimate_mean", s.friction_estimate_mean}});
    };
    note(o.cfg.world.seed, r.summary);
    quadfx::sim::RunConfig other = o.cfg;
    other.record = false;
    for (int k = 1; k < seeds; ++k) {
      other.world.seed = o.cfg.world.seed + static_cast<std::uint64_t>(k);
      const quadfx::sim::RunResult rk = quadfx::sim::run_episode(other);
      runs.push_back(rk.summary);
      note(other.world.seed, rk.summary);
      r.wall_s += rk.wall_s;
      r.physics_steps += rk.physics_steps;
    }
    const quadfx::sim::PooledSummary pooled = quadfx::sim::pool_summaries(runs.data(), static_cast<int>(runs.size()));
    r.summary = pooled.pooled;
    const double dt_exact = std::round(static_cast<double>(o.cfg.world.dt_s) * 1e9) * 1e-9;
    r.simulated_s = static_cast<double>(r.physics_steps) * dt_exact /
                    static_cast<double>(o.cfg.world.substeps);  // all seeds, like wall_s and physics_steps
    summary = quadfx::sim::summary_json(o.cfg, r);
    summary["seeds"] = seeds;
    summary["speed_std_over_seeds_mps"] = pooled.speed_std_over_runs_mps;
    summary["heading_drift_abs_max_deg"] = pooled.heading_drift_abs_max_deg;
    summary["lateral_drift_abs_max_m"] = pooled.lateral_drift_abs_max_m;
    summary["progress_pct_min"] = pooled.progress_pct_min;
    summary["seeds_identical"] = !randomised(o.cfg.world.randomisation);
    summary["per_seed"] = per_seed;
    summary["pooled_over_seeds"] = "slip over all stances of all seeds; speed, agreement, CoM change, friction estimate "
                                   "(mean, last): mean of seeds; "
                                   "tracking errors: RMS over seeds; progress, drift, base height: mean of seeds "
                                   "(heading drift: mean of |drift|, worst beside it); falls: total";
  }
  summary["contact"] = contact_field(o);
  if (!out_dir.empty()) {
    quadfx::sim::write_file_atomic(out_dir + "/timeseries.csv", quadfx::sim::timeseries_csv(r));
    quadfx::sim::write_file_atomic(out_dir + "/summary.json", quadfx::sim::summary_text(summary));
    if (plot) quadfx::sim::write_plots(out_dir, o.cfg, r, plot_options);
    if (o.cfg.replay_fps > 0.0) {
      quadfx::sim::write_file_atomic(out_dir + "/" + quadfx::sim::kReplayFileName, quadfx::sim::encode_replay(o.cfg, r, summary));
    }
  }
  if (json) {
    std::cout << quadfx::sim::summary_text(summary);
  } else {
    std::cout << quadfx::sim::format_summary_table(o.cfg, r);
    if (seeds > 1) {
      char line[512];
      std::snprintf(line, sizeof line,
                    "  seeds            %d (%llu .. %llu), pooled; speed std over seeds %.3f m/s; worst seed: heading drift "
                    "%.1f deg, lateral drift %.2f m, progress %.1f%%; time series and plots of seed %llu%s\n",
                    seeds, static_cast<unsigned long long>(o.cfg.world.seed),
                    static_cast<unsigned long long>(o.cfg.world.seed + static_cast<std::uint64_t>(seeds - 1)),
                    summary["speed_std_over_seeds_mps"].get<double>(), summary["heading_drift_abs_max_deg"].get<double>(),
                    summary["lateral_drift_abs_max_m"].get<double>(), summary["progress_pct_min"].get<double>(),
                    static_cast<unsigned long long>(o.cfg.world.seed),
                    summary["seeds_identical"].get<bool>() ? " (the runs are identical: no randomisation)" : "");
      std::cout << line;
    }
    if (!out_dir.empty()) {
      std::cout << "  wrote            " << out_dir << "/timeseries.csv, summary.json"
                << (plot ? ", com_height.png, speed.png, foot_slip.png, friction.png, heading.png, gait.png" : "")
                << (o.cfg.replay_fps > 0.0 ? std::string(", ") + quadfx::sim::kReplayFileName + " (quadfx-sim view " + out_dir + ")" : "")
                << "\n";
    }
  }
  return 0;
}

}  // namespace quadfx::sim::tool
