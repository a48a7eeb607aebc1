// quadfx-sim sweep: grid expansion, the local runner (threads, progress, resume) and job lists.
#include "sweep.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "quadfx/sim/run.hpp"

namespace quadfx::sim::sweep {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

[[noreturn]] void bad(const std::string& source, const std::string& key, const std::string& why) {
  throw std::invalid_argument(source + ": '" + key + "': " + why);
}

/// A key's values as a list (a scalar is a list of one); `fallback` when the key is absent.
std::vector<json> axis(const json& grid, const std::string& key, const std::string& source, std::vector<json> fallback) {
  const auto it = grid.find(key);
  if (it == grid.end()) return fallback;
  if (it->is_array()) {
    if (it->empty()) bad(source, key, "an empty list gives no cells");
    return std::vector<json>(it->begin(), it->end());
  }
  return {*it};
}

double number(const json& v, const std::string& source, const std::string& key) {
  if (!v.is_number()) bad(source, key, "expected a number, got " + v.dump());
  return v.get<double>();
}

std::string text(const json& v, const std::string& source, const std::string& key) {
  if (!v.is_string()) bad(source, key, "expected a string, got " + v.dump());
  return v.get<std::string>();
}

/// The gait frequency of "auto": what sweep_decision_table.py and measure_targets.py use.
double auto_freq(const std::string& gait, double vx) {
  if (gait != "trot") return 4.0;
  const double v = std::fabs(vx);
  return v <= 0.5 ? 2.0 : v <= 1.0 ? 2.5 : 3.0;
}

std::vector<std::uint64_t> seeds(const json& grid, const std::string& source) {
  std::vector<std::uint64_t> out;
  for (const json& v : axis(grid, "seed", source, {json(1)})) {
    if (v.is_number_integer() && v.get<long long>() >= 0) {
      out.push_back(static_cast<std::uint64_t>(v.get<long long>()));
    } else if (v.is_string()) {
      const std::string s = v.get<std::string>();
      unsigned long long a = 0, b = 0;
      char tail = 0;
      if (std::sscanf(s.c_str(), "%llu-%llu%c", &a, &b, &tail) != 2 || b < a || b - a > 100000) {
        bad(source, "seed", "'" + s + "' is not a range A-B with A <= B");
      }
      for (unsigned long long k = a; k <= b; ++k) out.push_back(k);
    } else {
      bad(source, "seed", "expected a non-negative integer or \"A-B\", got " + v.dump());
    }
  }
  return out;
}

struct ControllerSpec {
  std::string name;
  std::string weights;  // absolute, empty: the build's
  bool is_float = false;
  std::string contact;  // empty: from the contact axis
};

ControllerSpec controller_spec(const json& v, const std::string& source) {
  ControllerSpec c;
  if (v.is_string()) {
    c.name = v.get<std::string>();
    return c;
  }
  if (!v.is_object()) bad(source, "controller", "expected a name or an object, got " + v.dump());
  for (auto it = v.begin(); it != v.end(); ++it) {
    if (it.key() == "name") {
      c.name = text(it.value(), source, "controller.name");
    } else if (it.key() == "weights") {
      c.weights = fs::absolute(text(it.value(), source, "controller.weights")).lexically_normal().string();
    } else if (it.key() == "float") {
      if (!it.value().is_boolean()) bad(source, "controller.float", "expected true or false");
      c.is_float = it.value().get<bool>();
    } else if (it.key() == "contact") {
      c.contact = text(it.value(), source, "controller.contact");
    } else {
      bad(source, "controller." + it.key(), "unknown key (known: name, weights, float, contact)");
    }
  }
  if (c.name.empty()) bad(source, "controller", "an object needs \"name\"");
  if (!c.weights.empty() && !c.is_float) bad(source, "controller.weights", "a weights folder runs with \"float\": true");
  return c;
}

void expand_one(const json& grid, const std::string& source, Expansion& out, std::set<std::string>& seen) {
  if (!grid.is_object()) throw std::invalid_argument(source + ": a grid must be a JSON object");
  static const std::set<std::string> known{"name", "gait", "vx", "freq", "mu", "combine", "controller",
                                           "com_height", "contact", "seed", "seconds", "skip", "args"};
  for (auto it = grid.begin(); it != grid.end(); ++it) {
    if (!known.count(it.key())) {
      bad(source, it.key(), "unknown key (known: name, gait, vx, freq, mu, combine, controller, com_height, contact, "
                            "seed, seconds, skip, args)");
    }
  }
  const double seconds = number(grid.value("seconds", json(20.0)), source, "seconds");
  const double skip = number(grid.value("skip", json(2.0)), source, "skip");
  if (!(seconds > skip)) bad(source, "seconds", "must exceed skip (" + num(skip) + " s)");
  std::vector<std::string> extra;
  for (const json& a : grid.value("args", json::array())) extra.push_back(text(a, source, "args"));
  const auto seed_list = seeds(grid, source);

  for (const json& cj : axis(grid, "controller", source, {json("reference")})) {
    const ControllerSpec ctl = controller_spec(cj, source);
    bool missing = false;
    if (!ctl.weights.empty() && !fs::exists(fs::path(ctl.weights) / "policy.safetensors")) {
      missing = true;
      if (std::find(out.missing_weights.begin(), out.missing_weights.end(), ctl.weights) == out.missing_weights.end()) {
        out.missing_weights.push_back(ctl.weights);
      }
    }
    for (const json& gj : axis(grid, "gait", source, {json("trot")})) {
      const std::string gait = text(gj, source, "gait");
      for (const json& vj : axis(grid, "vx", source, {json(0.5)})) {
        const double vx = number(vj, source, "vx");
        for (const json& fj : axis(grid, "freq", source, {json("auto")})) {
          double freq = 0;
          if (fj.is_string() && fj.get<std::string>() == "auto") {
            freq = auto_freq(gait, vx);
          } else {
            freq = number(fj, source, "freq");
          }
          for (const json& hj : axis(grid, "com_height", source, {json(nullptr)})) {
            for (const json& kj : axis(grid, "contact", source, {json(nullptr)})) {
              for (const json& mj : axis(grid, "mu", source, {json(1.0)})) {
                for (const json& xj : axis(grid, "combine", source, {json("average")})) {
                  for (std::uint64_t seed : seed_list) {
                    std::vector<std::string> a{"--controller", ctl.name};
                    if (!ctl.weights.empty()) a.insert(a.end(), {"--weights", ctl.weights});
                    if (ctl.is_float) a.push_back("--float");
                    a.insert(a.end(), {"--gait", gait, "--vx", num(vx), "--freq", num(freq)});
                    if (!hj.is_null()) a.insert(a.end(), {"--com-height", num(number(hj, source, "com_height"))});
                    const std::string contact = !ctl.contact.empty() ? ctl.contact
                                                : kj.is_null()       ? std::string()
                                                                     : text(kj, source, "contact");
                    if (!contact.empty()) a.insert(a.end(), {"--contact", contact});
                    a.insert(a.end(), {"--mu", num(number(mj, source, "mu")), "--combine", text(xj, source, "combine"),
                                       "--seed", std::to_string(seed), "--seconds", num(seconds), "--skip", num(skip)});
                    a.insert(a.end(), extra.begin(), extra.end());
                    Cell cell{a, ""};
                    for (const std::string& w : a) cell.id += (cell.id.empty() ? "" : " ") + w;
                    if (!seen.insert(cell.id).second) continue;
                    if (missing) {
                      ++out.skipped_cells;
                      continue;
                    }
                    out.cells.push_back(std::move(cell));
                  }
                }
              }
            }
          }
        }
      }
    }
  }
}

double cell_seconds(const Cell& c) {
  for (std::size_t i = 0; i + 1 < c.args.size(); ++i) {
    if (c.args[i] == "--seconds") return std::strtod(c.args[i + 1].c_str(), nullptr);
  }
  return 20.0;
}

std::string minutes(double s) {
  char buf[32];
  if (s < 60) {
    std::snprintf(buf, sizeof buf, "%.0f s", s);
  } else {
    std::snprintf(buf, sizeof buf, "%.1f min", s / 60.0);
  }
  return buf;
}

void check_all(const Expansion& grid, const CellChecker& check) {
  // Every distinct controller/option combination fails alike: check each cell, report the first.
  for (const Cell& c : grid.cells) {
    try {
      check(c.args);
    } catch (const std::exception& e) {
      throw std::invalid_argument("cell '" + c.id + "': " + e.what());
    }
  }
}

}  // namespace

Expansion expand(const json& spec, const std::string& source) {
  Expansion out;
  std::set<std::string> seen;
  if (spec.is_object() && spec.contains("grids")) {
    const json& grids = spec["grids"];
    if (!grids.is_array() || grids.empty()) throw std::invalid_argument(source + ": 'grids' must be a non-empty list");
    for (std::size_t i = 0; i < grids.size(); ++i) {
      const std::string name = grids[i].is_object() ? grids[i].value("name", std::to_string(i)) : std::to_string(i);
      expand_one(grids[i], source + " grid " + name, out, seen);
    }
  } else {
    expand_one(spec, source, out, seen);
  }
  return out;
}

Expansion expand_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read the grid file " + path);
  const json spec = json::parse(in, nullptr, false, /*ignore_comments=*/true);
  if (spec.is_discarded()) throw std::invalid_argument(path + ": not valid JSON");
  return expand(spec, path);
}

std::string self_exe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("quadfx-sim") : p.string();
}

std::string command_line(const std::string& exe, const std::vector<std::string>& args) {
  auto quote = [](const std::string& w) {
    if (!w.empty() && w.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_.,:/=+@%") ==
                          std::string::npos) {
      return w;
    }
    std::string q = "'";
    for (char ch : w) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
    return q + "'";
  };
  std::string line = quote(exe) + " run";
  for (const std::string& a : args) line += " " + quote(a);
  return line + " --row";
}

std::vector<std::string> done_cells(const std::string& rows_path) {
  std::vector<std::string> ids;
  std::error_code ec;
  if (!fs::exists(rows_path, ec)) return ids;
  std::string data;
  {
    std::ifstream in(rows_path, std::ios::binary);
    if (!in) throw std::runtime_error("cannot read " + rows_path);
    std::ostringstream ss;
    ss << in.rdbuf();
    data = ss.str();
  }
  if (!data.empty() && data.back() != '\n') {
    const std::size_t keep = data.rfind('\n') == std::string::npos ? 0 : data.rfind('\n') + 1;
    std::fprintf(stderr, "quadfx-sim sweep: %s: dropping an unfinished last line (%zu bytes)\n", rows_path.c_str(),
                 data.size() - keep);
    fs::resize_file(rows_path, keep);
    data.resize(keep);
  }
  std::istringstream lines(data);
  std::string line;
  for (int n = 1; std::getline(lines, line); ++n) {
    if (line.empty()) continue;
    const json row = json::parse(line, nullptr, false);
    if (row.is_discarded() || !row.is_object() || !row.contains("cell") || !row["cell"].is_string()) {
      throw std::runtime_error(rows_path + ":" + std::to_string(n) + ": not a sweep row");
    }
    ids.push_back(row["cell"].get<std::string>());
  }
  return ids;
}

int run_local(const Expansion& grid, const SweepOptions& o, const CellChecker& check, const CellRunner& run) {
  if (o.jobs < 1) throw std::invalid_argument("--jobs must be at least 1");
  check_all(grid, check);
  const std::vector<std::string> done_list = done_cells(o.out);
  const std::set<std::string> done(done_list.begin(), done_list.end());
  std::vector<const Cell*> todo;
  for (const Cell& c : grid.cells) {
    if (!done.count(c.id)) todo.push_back(&c);
  }
  for (const std::string& w : grid.missing_weights) {
    std::fprintf(stderr, "quadfx-sim sweep: %s has no policy.safetensors (not trained yet): its cells are skipped\n",
                 w.c_str());
  }
  double total_s = 0;
  for (const Cell* c : todo) total_s += cell_seconds(*c);
  std::fprintf(stderr, "quadfx-sim sweep: %zu cells, %zu already in %s, %zu to run (%.0f simulated s) on %d threads\n",
               grid.cells.size(), grid.cells.size() - todo.size(), o.out.c_str(), todo.size(), total_s, o.jobs);

  std::FILE* f = std::fopen(o.out.c_str(), "ab");
  if (f == nullptr) throw std::runtime_error("cannot append to " + o.out);
  std::mutex mu;
  std::atomic<std::size_t> next{0};
  std::size_t finished = 0;
  double done_s = 0;
  std::vector<std::string> errors;
  const auto t0 = std::chrono::steady_clock::now();
  auto last_print = t0;
  auto worker = [&] {
    for (;;) {
      const std::size_t k = next.fetch_add(1);
      if (k >= todo.size()) return;
      const Cell& c = *todo[k];
      std::string line, error;
      try {
        line = run(c.args).dump() + "\n";
      } catch (const std::exception& e) {
        error = "cell '" + c.id + "': " + e.what();
      }
      std::lock_guard<std::mutex> lock(mu);
      if (error.empty()) {
        if (std::fwrite(line.data(), 1, line.size(), f) != line.size() || std::fflush(f) != 0) {
          errors.push_back("write failed: " + o.out);
        }
      } else {
        errors.push_back(error);
      }
      ++finished;
      done_s += cell_seconds(c);
      const auto now = std::chrono::steady_clock::now();
      const double elapsed = std::chrono::duration<double>(now - t0).count();
      if (!o.quiet && (finished == todo.size() || now - last_print > std::chrono::seconds(5))) {
        last_print = now;
        const double eta = done_s > 0 ? elapsed * (total_s - done_s) / done_s : 0.0;
        std::fprintf(stderr, "quadfx-sim sweep: %zu/%zu cells, %s elapsed, ETA %s (%.0fx real time overall)%s\n",
                     finished, todo.size(), minutes(elapsed).c_str(), minutes(eta).c_str(),
                     elapsed > 0 ? done_s / elapsed : 0.0, errors.empty() ? "" : ", errors");
      }
    }
  };
  std::vector<std::thread> threads;
  const int n = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(o.jobs), std::max<std::size_t>(1, todo.size())));
  for (int i = 0; i < n; ++i) threads.emplace_back(worker);
  for (std::thread& t : threads) t.join();
  std::fclose(f);
  for (const std::string& e : errors) std::fprintf(stderr, "quadfx-sim sweep: error: %s\n", e.c_str());
  return static_cast<int>(errors.size());
}

void emit_jobs(const Expansion& grid, const std::string& dir, const std::string& exe, const std::string& done_rows,
               const CellChecker& check) {
  check_all(grid, check);
  std::set<std::string> done;
  if (!done_rows.empty()) {
    const auto d = done_cells(done_rows);
    done.insert(d.begin(), d.end());
  }
  fs::create_directories(dir);
  const std::string abs_dir = fs::absolute(dir).lexically_normal().string();
  std::string jobs;
  std::size_t n = 0;
  for (const Cell& c : grid.cells) {
    if (done.count(c.id)) continue;
    jobs += command_line(exe, c.args) + "\n";
    ++n;
  }
  write_file_atomic(dir + "/jobs.txt", jobs);
  // Slurm caps an array (MaxArraySize, 1001 by default): at most 1000 tasks, each a run of lines.
  const std::size_t tasks = std::max<std::size_t>(1, std::min<std::size_t>(n, 1000));
  const std::size_t per = (n + tasks - 1) / tasks;
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# Generated by quadfx-sim sweep --emit-jobs: a Slurm job array over jobs.txt (" << n << " commands, " << per
    << " per task). Submit: sbatch " << abs_dir << "/sweep.sbatch\n"
    << "# Each task writes rows/task-N.jsonl; merge with: quadfx-sim report " << abs_dir << "/rows -o report/\n"
    << "#SBATCH --job-name=quadfx-sweep\n"
    << "#SBATCH --array=1-" << tasks << "\n"
    << "#SBATCH --cpus-per-task=1\n"
    << "#SBATCH --output=" << abs_dir << "/slurm-%A_%a.log\n"
    << "set -euo pipefail\n"
    << "dir=" << abs_dir << "\n"
    << "first=$(( (SLURM_ARRAY_TASK_ID - 1) * " << per << " + 1 ))\n"
    << "last=$(( first + " << per - 1 << " ))\n"
    << "mkdir -p \"$dir/rows\"\n"
    << "out=\"$dir/rows/task-$SLURM_ARRAY_TASK_ID.jsonl\"\n"
    << "sed -n \"${first},${last}p\" \"$dir/jobs.txt\" | while IFS= read -r cmd; do bash -c \"$cmd\"; done > \"$out.tmp\"\n"
    << "mv \"$out.tmp\" \"$out\"\n";
  write_file_atomic(dir + "/sweep.sbatch", s.str());
  fs::permissions(dir + "/sweep.sbatch", fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                  fs::perm_options::add);
  std::printf("wrote %s/jobs.txt (%zu commands; %zu cells already in %s) and %s/sweep.sbatch (%zu array tasks)\n"
              "  local or ssh hosts:  parallel < %s/jobs.txt > rows.jsonl    (add --sshloginfile HOSTS; the\n"
              "                       executable and weights must exist at the same paths there)\n"
              "  Slurm:               sbatch %s/sweep.sbatch                  (rows in %s/rows/)\n"
              "  then:                quadfx-sim report rows.jsonl %s/rows -o report/\n",
              dir.c_str(), n, done.size(), done_rows.empty() ? "(no --out)" : done_rows.c_str(), dir.c_str(), tasks,
              dir.c_str(), dir.c_str(), abs_dir.c_str(), abs_dir.c_str());
}

}  // namespace quadfx::sim::sweep
