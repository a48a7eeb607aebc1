// quadfx-sim sweep (a grid of run cells) and quadfx-sim report (the report generator).
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include "quadfx/sim/replay.hpp"
#include "sim_commands.hpp"
#include "sweep.hpp"

namespace quadfx::sim::tool {

namespace {

// replays_dir non-empty: the cell's replay too, as replays_dir/<replay_file_name(cell)>.
nlohmann::json run_cell(const std::vector<std::string>& args, const std::string& replays_dir) {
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

}  // namespace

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

}  // namespace quadfx::sim::tool
