// quadfx-sim sweep: a grid of `quadfx-sim run` cells, run on the local cores or written out as
// job lists for GNU parallel and Slurm. Internal to the quadfx-sim executable.
//
// A cell is the argument list of one `quadfx-sim run` (one seed); its id is those arguments
// joined by spaces. Every run gives one row, one JSON object on one line:
//   {"cell": ID, "command": "/abs/quadfx-sim run ID --row", "summary": {summary.json minus
//    the wall-clock fields, plus "contact" and "weights"}}
// so a row made in-process, by `quadfx-sim run ID --row` under GNU parallel, over ssh or in a
// Slurm array task is the same bytes for the same binary and cell.
//
// Grid file (JSON): one grid object, or {"grids": [grid, ...]} (the union of their cells).
// A grid's keys are axes (a value or a list of values; the cells are their product):
//   gait        "trot" | ["pronk", "trot", "pace", "bound"]
//   vx          m/s
//   freq        Hz, or "auto": trot 2 Hz up to 0.5 m/s, 2.5 Hz up to 1.0, else 3; other gaits 4
//   mu          ground coefficient
//   combine     "average" | "multiply"
//   controller  a name ("reference") or an object {"name": "policy", "weights": DIR,
//               "float": true, "contact": "binary"}; a weights DIR without policy.safetensors
//               is skipped (listed as not trained yet)
//   com_height  m, or null (the controller's own: adaptive chooses it)
//   contact     "tanh" | "binary" | null (the controller's default: the policy's training)
//   seed        integer, or "A-B" for A .. B
// and scalars: "seconds" (default 20), "skip" (default 2), "args" (extra run arguments,
// e.g. ["--motor-strength", "0.9:1.1"]).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace quadfx::sim::sweep {

struct Cell {
  std::vector<std::string> args;  // `quadfx-sim run` arguments
  std::string id;                 // args joined by spaces
};

struct Expansion {
  std::vector<Cell> cells;                // in grid order, duplicates removed
  std::vector<std::string> missing_weights;  // weights folders skipped (no policy.safetensors)
  int skipped_cells = 0;                  // cells of those folders
};

/// The cells of a grid spec (see above). Throws std::invalid_argument naming `source` and the
/// key that is wrong.
Expansion expand(const nlohmann::json& spec, const std::string& source);
/// Reads and expands a grid file.
Expansion expand_file(const std::string& path);

/// Runs one cell and returns its row (throws std::invalid_argument / std::runtime_error).
using CellRunner = std::function<nlohmann::json(const std::vector<std::string>& args)>;
/// Parses a cell's arguments only (throws the reason when they are wrong).
using CellChecker = std::function<void(const std::vector<std::string>& args)>;

/// The executable's absolute path (/proc/self/exe).
std::string self_exe();
/// "EXE run ARG ... --row", each word shell-quoted when it needs it.
std::string command_line(const std::string& exe, const std::vector<std::string>& args);

/// The cell ids of the rows in a JSON-lines file (none when it does not exist). A final line
/// without its newline (an interrupted write) is cut off the file. Throws on a bad line.
std::vector<std::string> done_cells(const std::string& rows_path);

struct SweepOptions {
  std::string out;  // rows file (JSON lines), appended to
  int jobs = 1;     // threads
  bool quiet = false;
};

/// Runs every cell not yet in options.out on `jobs` threads, appending one row per cell,
/// with progress and ETA on stderr. Returns the number of failed cells (their errors printed).
int run_local(const Expansion& grid, const SweepOptions& options, const CellChecker& check, const CellRunner& run);

/// Writes DIR/jobs.txt (one command per cell not yet in `done_rows`), DIR/sweep.sbatch (a
/// Slurm job array over those lines) and prints how to run them.
void emit_jobs(const Expansion& grid, const std::string& dir, const std::string& exe, const std::string& done_rows,
               const CellChecker& check);

}  // namespace quadfx::sim::sweep
