// quadfx-sim: closed-loop runs of a controller on the Bullet Go1-class robot, sweeps, the
// report, the 3D viewer and a benchmark. This file is the command line alone; each
// sub-command is a function of sim_commands.hpp (run_command.cpp, sweep_command.cpp,
// bench.cpp) or of the library (view_main, hil_main).
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "quadfx/sim/cli_options.hpp"
#include "quadfx/sim/controllers.hpp"
#include "quadfx/sim/replay.hpp"
#include "quadfx/sim/run.hpp"
#include "sim_commands.hpp"

#if defined(QUADFX_SIM_HAVE_HIL)
#include "quadfx/hil/cli.hpp"
#endif

using namespace quadfx::sim::tool;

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
