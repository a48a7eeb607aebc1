// quadfx-sim: closed-loop runs of a controller on the Bullet Go1-class robot, and a benchmark.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "quadfx/fw/adaptive_controller.hpp"
#include "quadfx/sim/cli_options.hpp"
#include "quadfx/sim/controllers.hpp"
#include "quadfx/sim/loop_bridge.hpp"
#include "quadfx/sim/replay.hpp"
#include "quadfx/sim/run.hpp"
#include "sweep.hpp"

#include <cerrno>
#include <cstring>
#include <unistd.h>

#if defined(QUADFX_SIM_HAVE_HIL)
#include "quadfx/hil/cli.hpp"
#endif

namespace {

// CPU time of the calling thread, s: on a shared machine this is the figure for "one core".
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The options of `run` and `bench`: the world and command options shared with quadfx-hil
// (quadfx/sim/cli_options.hpp) and the simulator's own (--controller, --float, --dt, ...).
struct CommonOptions {
  std::string controller = "reference";
  std::string contact;  // --contact (empty: the controller's default)
  quadfx::sim::RunCliOptions shared;
  quadfx::sim::RunConfig cfg;
};

// The shared option groups with the simulator's own options between them, in the --help
// order the tool has always had. The episode options (--seconds, --skip, --start-x,
// --keep-going) belong to `run` alone: bench's --seconds means something else.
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

// replays_dir non-empty: the cell's replay too, as replays_dir/<replay_file_name(cell)>.
nlohmann::json run_cell(const std::vector<std::string>& args, const std::string& replays_dir = {}) {
  CommonOptions o;
  parse_cell(args, o);
  o.cfg.record = false;
  if (!replays_dir.empty()) o.cfg.replay_fps = quadfx::sim::kReplayDefaultFps;
  const quadfx::sim::RunResult r = quadfx::sim::run_episode(o.cfg);
  nlohmann::json row = make_row(args, o, r);
  if (!replays_dir.empty()) {
    quadfx::sim::write_file_atomic(replays_dir + "/" + quadfx::sim::replay_file_name(row["cell"].get<std::string>()),
                                   quadfx::sim::encode_replay(o.cfg, r, row["summary"]));
  }
  return row;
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

// The grid of `sweep` from its axis flags (instead of a file): one grid object (sweep.hpp).
struct GridFlags {
  std::vector<std::string> gait, vx, freq, mu, combine, controller, com_height, contact, seed, args;
  double seconds = 20.0, skip = 2.0;
  bool any() const {
    return !(gait.empty() && vx.empty() && freq.empty() && mu.empty() && combine.empty() && controller.empty() &&
             com_height.empty() && contact.empty() && seed.empty() && args.empty());
  }
};

nlohmann::json grid_from_flags(const GridFlags& g) {
  nlohmann::json grid = {{"seconds", g.seconds}, {"skip", g.skip}};
  auto numbers = [&](const char* key, const char* flag, const std::vector<std::string>& v, bool allow_text) {
    if (v.empty()) return;
    nlohmann::json list = nlohmann::json::array();
    for (const std::string& t : v) {
      char* end = nullptr;
      const double x = std::strtod(t.c_str(), &end);
      if (end != t.c_str() && *end == '\0') {
        list.push_back(x);
      } else if (allow_text) {
        list.push_back(t);
      } else {
        throw std::invalid_argument(std::string(flag) + ": '" + t + "' is not a number");
      }
    }
    grid[key] = list;
  };
  auto words = [&](const char* key, const std::vector<std::string>& v) {
    if (!v.empty()) grid[key] = v;
  };
  words("gait", g.gait);
  numbers("vx", "--vx", g.vx, false);
  numbers("freq", "--freq", g.freq, true);  // or "auto"
  numbers("mu", "--mu", g.mu, false);
  words("combine", g.combine);
  words("controller", g.controller);
  numbers("com_height", "--com-height", g.com_height, false);
  words("contact", g.contact);
  if (!g.seed.empty()) {
    nlohmann::json list = nlohmann::json::array();
    for (const std::string& t : g.seed) {
      if (t.find('-') != std::string::npos) {
        list.push_back(t);
      } else {
        char* end = nullptr;
        const unsigned long long v = std::strtoull(t.c_str(), &end, 10);
        if (end == t.c_str() || *end != '\0') throw std::invalid_argument("--seed: '" + t + "' is not a seed or A-B");
        list.push_back(v);
      }
    }
    grid["seed"] = list;
  }
  words("args", g.args);
  return grid;
}

int cmd_sweep(const std::string& grid_file, const GridFlags& flags, const std::string& out, int jobs,
              const std::string& emit_dir, const std::string& sim_path, bool quiet, const std::string& replays_dir) {
  namespace sw = quadfx::sim::sweep;
  if (!grid_file.empty() && flags.any()) throw std::invalid_argument("give a grid file or axis flags, not both");
  if (grid_file.empty() && !flags.any()) throw std::invalid_argument("give a grid file (GRID) or axis flags (--gait, --vx, ...)");
  const sw::Expansion grid = grid_file.empty() ? sw::expand(grid_from_flags(flags), "the sweep flags") : sw::expand_file(grid_file);
  const sw::CellChecker check = [](const std::vector<std::string>& args) {
    CommonOptions o;
    parse_cell(args, o);
  };
  if (!replays_dir.empty() && !emit_dir.empty()) throw std::invalid_argument("--replays writes the replays of cells run here: not with --emit-jobs");
  if (!emit_dir.empty()) {
    sw::emit_jobs(grid, emit_dir, sim_path.empty() ? sw::self_exe() : sim_path, out, check);
    return 0;
  }
  if (out.empty()) throw std::invalid_argument("--out ROWS.jsonl is needed (or --emit-jobs DIR)");
  sw::SweepOptions so;
  so.out = out;
  so.jobs = jobs;
  so.quiet = quiet;
  if (!replays_dir.empty()) std::filesystem::create_directories(replays_dir);
  const int failed = sw::run_local(grid, so, check, [&replays_dir](const std::vector<std::string>& args) {
    return run_cell(args, replays_dir);
  });
  return failed == 0 ? 0 : 3;
}

// `quadfx-sim report ...`: the report generator (host_sim/report/report.py) with this
// executable for the runs it makes itself.
int report_main(int argc, char** argv) {
  // Found beside the executable (a build tree's source folders, or <prefix>/share/quadfx), not
  // by a source path compiled in.
  const std::string script =
      quadfx::sim::find_near_executable({"host_sim/report/report.py", "share/quadfx/report/report.py"});
  if (script.empty()) {
    std::fprintf(stderr, "quadfx-sim report: host_sim/report/report.py not found beside %s or its parent folders\n",
                 quadfx::sim::sweep::self_exe().c_str());
    return 2;
  }
  std::vector<std::string> words{"/usr/bin/python3", script, "--sim", quadfx::sim::sweep::self_exe()};
  for (int i = 1; i < argc; ++i) words.emplace_back(argv[i]);
  std::vector<char*> cargv;
  for (std::string& w : words) cargv.push_back(w.data());
  cargv.push_back(nullptr);
  execv(cargv[0], cargv.data());
  std::fprintf(stderr, "quadfx-sim report: cannot run %s %s: %s\n", words[0].c_str(), words[1].c_str(), std::strerror(errno));
  return 2;
}

// True when runs with different seeds differ (the seed draws motor strength and sensor noise).
bool randomised(const quadfx::sim::Randomisation& r) {
  return r.motor_strength_max > r.motor_strength_min || r.gyro_noise_rad_s > 0.0f || r.gravity_noise > 0.0f ||
         r.joint_pos_noise_rad > 0.0f || r.joint_vel_noise_rad_s > 0.0f;
}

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
      std::cout << "  seeds            " << seeds << " (" << o.cfg.world.seed << " .. " << o.cfg.world.seed + static_cast<std::uint64_t>(seeds - 1)
                << "), pooled; speed std over seeds " << summary["speed_std_over_seeds_mps"].get<double>()
                << " m/s; worst seed: heading drift " << summary["heading_drift_abs_max_deg"].get<double>()
                << " deg, lateral drift " << summary["lateral_drift_abs_max_m"].get<double>() << " m, progress "
                << summary["progress_pct_min"].get<double>() << "%; time series and plots of seed " << o.cfg.world.seed
                << (summary["seeds_identical"].get<bool>() ? " (the runs are identical: no randomisation)" : "") << "\n";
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

// Times one robot walking: physics alone, controller alone, and variants of the physics
// settings that cost time.
int cmd_bench(CommonOptions& o, double seconds) {
  finish_common(o);
  struct Variant {
    const char* name;
    int solver_iterations;
    bool joint_limits;
    int substeps;
  };
  const Variant variants[] = {
      {"default (10 iterations, joint limits, 1 substep)", o.cfg.world.solver_iterations, o.cfg.world.joint_limits, o.cfg.world.substeps},
      {"no joint-limit constraints", o.cfg.world.solver_iterations, false, o.cfg.world.substeps},
      {"5 solver iterations", 5, o.cfg.world.joint_limits, o.cfg.world.substeps},
      {"20 solver iterations", 20, o.cfg.world.joint_limits, o.cfg.world.substeps},
      {"no joint limits, 5 iterations", 5, false, o.cfg.world.substeps},
      {"2 substeps (400 Hz physics)", o.cfg.world.solver_iterations, o.cfg.world.joint_limits, 2},
  };
  std::printf("quadfx-sim bench: controller %s, gait %s, vx %.2f m/s, %.1f s simulated per variant, dt %.4f s\n",
              o.cfg.controller.c_str(), quadfx::sim::gait_name(o.cfg.commands.gait), o.cfg.commands.vx_mps, seconds,
              o.cfg.world.dt_s);
  std::printf("%-48s %12s %11s %12s %11s %9s %8s %6s\n", "variant", "phys st/s", "phys RTF", "cpu st/s", "cpu RTF", "loop RTF",
              "ctrl us", "falls");
  for (const Variant& v : variants) {
    quadfx::sim::WorldConfig wc = o.cfg.world;
    wc.solver_iterations = v.solver_iterations;
    wc.joint_limits = v.joint_limits;
    wc.substeps = v.substeps;
    quadfx::sim::World world(wc);
    world.reset(o.cfg.reset);
    auto owned = quadfx::sim::make_controller(o.cfg.controller, o.cfg.controller_options);
    quadfx::sim::LoopBridge ctl(owned->get(), o.cfg.controller_options.robot);  // the board's loop
    const auto steps = static_cast<long>(seconds / static_cast<double>(wc.dt_s));
    double t_phys = 0.0, t_ctl = 0.0, cpu_phys = 0.0;
    int falls = 0;
    using clock = std::chrono::steady_clock;
    for (long k = 0; k < steps; ++k) {
      const auto a = clock::now();
      const quadfx::fw::Actuation& act = ctl.step(world.sensors(), o.cfg.commands);
      const auto b = clock::now();
      const double cpu0 = thread_cpu_s();
      world.apply(act);
      world.step();
      cpu_phys += thread_cpu_s() - cpu0;
      const auto c = clock::now();
      t_ctl += std::chrono::duration<double>(b - a).count();
      t_phys += std::chrono::duration<double>(c - b).count();
      if (world.truth().fallen) {
        ++falls;
        world.reset(o.cfg.reset);
        ctl.reset();
      }
    }
    const double sim_s = static_cast<double>(steps) * static_cast<double>(wc.dt_s);
    const double phys_steps = static_cast<double>(steps) * wc.substeps;
    std::printf("%-48s %12.0f %11.0f %12.0f %11.0f %9.0f %8.2f %6d\n", v.name, phys_steps / t_phys, sim_s / t_phys,
                phys_steps / cpu_phys, sim_s / cpu_phys, sim_s / (t_phys + t_ctl),
                1e6 * t_ctl / static_cast<double>(steps), falls);
  }
  std::printf("phys: wall clock of World::apply+step (Bullet step, PD every physics step, sensors, truth); cpu: same on\n"
              "this thread's CPU clock (excludes time other processes take the core); loop: physics + controller, wall.\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
#if defined(QUADFX_SIM_HAVE_HIL)
  // The HIL bridge owns its options (the same as run's, plus the board's).
  if (argc >= 2 && std::string(argv[1]) == "hil") return quadfx::hil::hil_main(argc - 1, argv + 1);
#endif
  if (argc >= 2 && std::string(argv[1]) == "report") return report_main(argc - 1, argv + 1);
  CLI::App app{"quadfx-sim: Bullet simulator of the quadfx Go1-class robot (closed-loop runs, metrics, benchmark)"};
  app.require_subcommand(1);

  CommonOptions run_opts;
  std::string out_dir;
  bool plot = false, json = false;
  int seeds = 1;
  CLI::App* run = app.add_subcommand("run", "run a controller in closed loop and report the metrics");
  add_common(*run, run_opts);
  quadfx::sim::add_run_options(*run, run_opts.cfg, run_opts.shared, quadfx::sim::kEpisodeOptions);
  run->add_option("--seeds", seeds, "run seeds seed .. seed+N-1 and pool the metrics (slip over all stances)")->capture_default_str();
  quadfx::sim::add_run_options(*run, run_opts.cfg, run_opts.shared, quadfx::sim::kFallOptions);
  run->add_option("--out", out_dir, "output folder: timeseries.csv, summary.json (and PNGs with --plot)");
  run->add_flag("--plot", plot,
                "write com_height.png, speed.png, foot_slip.png, friction.png, heading.png, gait.png into --out (gnuplot)");
  std::string gait_window;
  run->add_option("--gait-window", gait_window,
                  "T0:T1: the gait diagram's window, s (default: 2 s around the first floor switch or patch, else the "
                  "2 s after --skip)");
  run->add_flag("--json", json, "print the summary JSON on stdout instead of the table");
  bool replay = false;
  double replay_fps = quadfx::sim::kReplayDefaultFps;
  run->add_flag("--replay", replay, "write --out/replay.qfxr for the 3D viewer (quadfx-sim view DIR; viewer/README.md)");
  run->add_option("--replay-fps", replay_fps, "replay frames per second (divides the control rate)")->capture_default_str();

  quadfx::sim::ViewOptions view_opts;
  CLI::App* view = app.add_subcommand("view", "show runs' replays in the 3D viewer: served on 127.0.0.1 (address printed) "
                                              "or written as one self-contained HTML file (--html)");
  view->add_option("DIR", view_opts.runs, "run folders with replay.qfxr (or .qfxr files), 1 - 4, side by side")->required();
  view->add_option("--html", view_opts.html_out, "write the page (viewer + replays, no network needed) to this file instead of serving it");
  view->add_option("--port", view_opts.port, "port on 127.0.0.1 (0: a free one)")->capture_default_str();
  view->add_option("--label", view_opts.labels, "a label per run (default: the folder names)")->delimiter(',');

  CommonOptions bench_opts;
  double bench_seconds = 20.0;
  CLI::App* bench = app.add_subcommand("bench", "physics steps per second and real-time factor, one robot walking");
  add_common(*bench, bench_opts);
  bench->add_option("--seconds", bench_seconds, "simulated seconds per variant")->capture_default_str()->check(CLI::PositiveNumber);

  bool row = false;
  run->add_flag("--row", row, "print the run's sweep row (one JSON line: cell, command, summary) instead of the table");

  std::string grid_file, sweep_out, emit_dir, sim_path;
  int sweep_jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool sweep_quiet = false;
  GridFlags gf;
  CLI::App* sweep = app.add_subcommand("sweep", "run a grid of `run` cells on the local cores (resumable), or write "
                                                "job lists for GNU parallel / Slurm (--emit-jobs)");
  sweep->add_option("GRID", grid_file, "grid file (JSON; host_sim/src/sweep.hpp), or the axis flags below");
  sweep->add_option("--out", sweep_out, "rows file (JSON lines), appended to; cells already in it are skipped");
  sweep->add_option("--jobs", sweep_jobs, "runs at a time (threads)")->capture_default_str()->check(CLI::PositiveNumber);
  sweep->add_option("--emit-jobs", emit_dir, "write DIR/jobs.txt (one command per cell not in --out) and DIR/sweep.sbatch "
                                             "instead of running");
  sweep->add_option("--sim-path", sim_path, "with --emit-jobs: the quadfx-sim path the commands use (default: this one)");
  sweep->add_flag("--quiet", sweep_quiet, "no progress lines");
  std::string sweep_replays;
  sweep->add_option("--replays", sweep_replays, "also write each cell's replay (50 frames/s) into this folder, one "
                                                "<cell>.qfxr per cell run (quadfx-sim view)");
  for (auto [flag, list, help] : std::initializer_list<std::tuple<const char*, std::vector<std::string>*, const char*>>{
           {"--gait", &gf.gait, "gaits, comma-separated"}, {"--vx", &gf.vx, "speeds, m/s"},
           {"--freq", &gf.freq, "gait frequencies, Hz, or auto"}, {"--mu", &gf.mu, "ground coefficients"},
           {"--combine", &gf.combine, "combine modes"}, {"--controller", &gf.controller, "controllers"},
           {"--com-height", &gf.com_height, "fixed CoM height offsets, m (write --com-height=-0.04,0)"},
           {"--contact", &gf.contact, "contact schedules"}, {"--seed", &gf.seed, "seeds, or ranges A-B"},
           {"--args", &gf.args, "extra run arguments for every cell (write --args=--motor-strength,0.9:1.1)"}}) {
    sweep->add_option(flag, *list, help)->delimiter(',');
  }
  sweep->add_option("--seconds", gf.seconds, "with axis flags: simulated seconds per cell")->capture_default_str();
  sweep->add_option("--skip", gf.skip, "with axis flags: seconds before the metrics window")->capture_default_str();
  app.add_subcommand("report", "merge sweep rows and write the paper's tables and figures (quadfx-sim report --help)");

  CLI::App* list = app.add_subcommand("controllers", "list the controllers this build knows");
#if defined(QUADFX_SIM_HAVE_HIL)
  app.add_subcommand("hil", "host-in-the-loop: firmware in QEMU against this simulator (quadfx-sim hil --help)");
#endif

  // Exit status of a bad command line: 2, naming the option (CLI11's own codes are 100+).
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    if (*run && row) {
      std::vector<std::string> args;  // the cell: run's arguments as given, without --row
      for (int i = 2; i < argc; ++i) {
        if (std::string(argv[i]) != "--row") args.emplace_back(argv[i]);
      }
      return cmd_run_row(run_opts, args, !out_dir.empty() || plot || json || !gait_window.empty(), seeds);
    }
    if (*run) {
      quadfx::sim::PlotOptions plot_options;
      if (!gait_window.empty()) {
        const auto w = quadfx::sim::split_colon_numbers(gait_window, "--gait-window", 2);
        if (!(w[0] >= 0.0 && w[1] > w[0] && std::isfinite(w[1]))) {
          throw std::invalid_argument("--gait-window '" + gait_window + "': needs 0 <= T0 < T1, finite");
        }
        if (!plot) throw std::invalid_argument("--gait-window needs --plot");
        if (w[0] >= run_opts.cfg.seconds) {
          throw std::invalid_argument("--gait-window '" + gait_window + "': starts at or after the end of the run (--seconds " +
                                      std::to_string(run_opts.cfg.seconds) + ")");
        }
        plot_options.gait_t0_s = w[0];
        plot_options.gait_t1_s = w[1];
      }
      if (replay) run_opts.cfg.replay_fps = replay_fps;
      if (!replay && run->count("--replay-fps") > 0) throw std::invalid_argument("--replay-fps needs --replay");
      return cmd_run(run_opts, out_dir, plot, plot_options, json, seeds);
    }
    if (*bench) return cmd_bench(bench_opts, bench_seconds);
    if (*view) return quadfx::sim::view_main(view_opts);
    if (*sweep) return cmd_sweep(grid_file, gf, sweep_out, sweep_jobs, emit_dir, sim_path, sweep_quiet, sweep_replays);
    if (*list) {
      for (const auto& e : quadfx::sim::controller_registry()) std::printf("%-12s %s\n", e.name.c_str(), e.description.c_str());
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "quadfx-sim: error: %s\n", e.what());
    return 2;
  }
  return 1;
}
