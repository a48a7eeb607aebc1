// quadfx-sim's sub-commands behind its command line (main.cpp): the options `run`, `bench`
// and the sweep cells share, and one function per sub-command. Throws std::invalid_argument
// with the reason on a bad option combination (main prints it and exits 2).
#pragma once

#include <CLI/CLI.hpp>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "quadfx/sim/cli_options.hpp"
#include "quadfx/sim/run.hpp"

namespace quadfx::sim::tool {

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
void add_common(CLI::App& app, CommonOptions& o);
// Turns the parsed options into the config; throws std::invalid_argument with the reason.
void finish_common(CommonOptions& o);
// The contact schedule the run's controller uses, for summaries ("tanh", "binary"; null: none).
nlohmann::json contact_field(const CommonOptions& o);
// A sweep cell (sweep.hpp) is the argument list of one `run` with one seed and no outputs:
// these options, parsed exactly as `run` parses them.
void parse_cell(const std::vector<std::string>& args, CommonOptions& o);
// One sweep row: the summary without the wall-clock fields (the same bytes wherever the cell
// ran), with the contact schedule and the weights folder, and the command that makes it.
nlohmann::json make_row(const std::vector<std::string>& args, const CommonOptions& o, const RunResult& r);

/// `run`: one episode (or --seeds N pooled), the summary table or JSON, --out files.
int cmd_run(CommonOptions& o, const std::string& out_dir, bool plot, const PlotOptions& plot_options, bool json,
            int seeds);
// `run ... --row`: the cell's row on one line (what a job of `sweep --emit-jobs` prints).
int cmd_run_row(CommonOptions& o, const std::vector<std::string>& args, bool other_outputs, int seeds);

// The grid of `sweep` from its axis flags (instead of a file): one grid object (sweep.hpp).
struct GridFlags {
  std::vector<std::string> gait, vx, freq, mu, combine, controller, com_height, contact, seed, args;
  double seconds = 20.0, skip = 2.0;
  bool any() const {
    return !(gait.empty() && vx.empty() && freq.empty() && mu.empty() && combine.empty() && controller.empty() &&
             com_height.empty() && contact.empty() && seed.empty() && args.empty());
  }
};

/// `sweep`: the grid (file or axis flags) run here (resumable) or written as job lists.
int cmd_sweep(const std::string& grid_file, const GridFlags& flags, const std::string& out, int jobs,
              const std::string& emit_dir, const std::string& sim_path, bool quiet, const std::string& replays_dir);
// `quadfx-sim report ...`: the report generator (host_sim/report/report.py) with this
// executable for the runs it makes itself.
int report_main(int argc, char** argv);

// Times one robot walking: physics alone, controller alone, and variants of the physics
// settings that cost time.
int cmd_bench(CommonOptions& o, double seconds);

}  // namespace quadfx::sim::tool
