// PNG plots of a run with gnuplot (gnuplot-nox), called as a subprocess on timeseries.csv and
// on a small file of derived series (heading and path drift) written beside it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "quadfx/sim/run.hpp"

namespace quadfx::sim {
namespace {

// timeseries.csv columns (1-based, see timeseries_csv()).
constexpr int kColT = 1, kColZ = 4, kColVx = 8, kColCom = 12, kColMu = 13, kColEstimate = 14;
constexpr int kColDesired = 20, kColContact = 28, kColSlip = 32;
constexpr const char* kPlots[] = {"com_height", "speed", "foot_slip", "friction", "heading", "gait"};

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char ch : s) {
    if (ch == '\'') {
      q += "'\\''";
    } else {
      q += ch;
    }
  }
  return q + "'";
}

/// A floor change during the run: a scheduled switch, or the base entering a patch.
struct FloorEvent {
  double t_s;
  std::string label;
};

std::vector<FloorEvent> floor_events(const RunConfig& c, const RunResult& r) {
  std::vector<FloorEvent> events;
  char buf[96];
  for (const FrictionSwitch& w : c.world.switches) {
    if (w.t_s > r.simulated_s) continue;
    std::snprintf(buf, sizeof buf, "switch to mu %.2g", static_cast<double>(w.mu));
    events.push_back({w.t_s, buf});
  }
  for (const FrictionPatch& p : c.world.patches) {
    for (const TimeRecord& t : r.series) {
      const float x = t.base_pos_m[0];
      if (x >= p.x_min_m && x <= p.x_max_m) {
        std::snprintf(buf, sizeof buf, "patch mu %.2g", static_cast<double>(p.mu));
        if (t.t_s > r.series.front().t_s) events.push_back({t.t_s, buf});
        break;
      }
    }
  }
  std::sort(events.begin(), events.end(), [](const FloorEvent& a, const FloorEvent& b) { return a.t_s < b.t_s; });
  return events;
}

/// Heading drift (unwrapped yaw minus the commanded turn, deg) and the base's displacement along
/// and across the commanded path (m) from t = 0, one row per recorded step: what summary.json's
/// heading_drift_deg / progress_m / lateral_drift_m are over the evaluation window.
std::string drift_series(const RunConfig& c, const RunResult& r) {
  std::string out;
  if (r.series.empty()) return out;
  const TimeRecord& first = r.series.front();
  PathTracker path;
  double x_prev = first.base_pos_m[0], y_prev = first.base_pos_m[1], t_prev = first.t_s;
  char buf[128];
  for (const TimeRecord& t : r.series) {
    path.add(t.rpy_rad[2], t.base_pos_m[0] - x_prev, t.base_pos_m[1] - y_prev, c.commands.vx_mps, c.commands.vy_mps,
             c.commands.wz_rad_s, t.t_s - t_prev);
    x_prev = t.base_pos_m[0];
    y_prev = t.base_pos_m[1];
    t_prev = t.t_s;
    std::snprintf(buf, sizeof buf, "%.4f,%.4f,%.4f,%.4f\n", t.t_s, path.heading_drift_deg(),
                  path.progress_m(), path.lateral_m());
    out += buf;
  }
  return out;
}

}  // namespace

void write_plots(const std::string& dir, const RunConfig& c, const RunResult& r, const PlotOptions& options) {
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) {
    throw std::runtime_error("--plot needs gnuplot on PATH (install gnuplot-nox)");
  }
  const std::string csv = dir + "/timeseries.csv";
  const std::string drift_csv = dir + "/.drift.csv";
  const double t_end = r.simulated_s;
  const std::vector<FloorEvent> events = floor_events(c, r);
  double g0, g1;
  if (options.gait_t0_s >= 0.0 && options.gait_t1_s > options.gait_t0_s) {
    if (options.gait_t0_s >= t_end) {
      char msg[160];
      std::snprintf(msg, sizeof msg, "--gait-window %g:%g starts after the run's end (%.2f s)", options.gait_t0_s,
                    options.gait_t1_s, t_end);
      throw std::invalid_argument(msg);
    }
    g0 = options.gait_t0_s;
    g1 = std::min(options.gait_t1_s, t_end);
  } else if (!events.empty()) {
    g0 = std::max(0.0, events.front().t_s - 1.0);
    g1 = std::min(t_end, g0 + 2.0);
  } else {
    g0 = std::min(c.metrics.skip_s, std::max(0.0, t_end - 2.0));
    g1 = std::min(t_end, g0 + 2.0);
  }
  char title[256];
  std::snprintf(title, sizeof title, "%s, %s, vx %.2f m/s, f %.2f Hz, mu %.2f (%s, effective %.3f)",
                c.controller.c_str(), gait_name(c.commands.gait), c.commands.vx_mps, c.commands.freq_hz,
                c.world.mu, to_string(c.world.combine), r.effective_mu_start);
  std::ostringstream g;
  g << "set datafile separator ','\n"
    << "set terminal pngcairo size 1000,500 noenhanced butt\n"
    << "set grid\nset key outside right\n"
    << "set title " << quote(title) << "\n"
    << "set xlabel 'time (s)'\n";
  // Floor changes as dashed vertical lines on every time plot but the gait diagram.
  int arrow = 1;
  for (const FloorEvent& e : events) {
    g << "set arrow " << arrow << " from " << e.t_s << ", graph 0 to " << e.t_s
      << ", graph 1 nohead dt 3 lw 1.5 lc rgb '#d62728' front\n"
      << "set label " << arrow << " " << quote(e.label) << " at " << e.t_s << ", graph 0.97 offset 0.5,0 tc rgb '#d62728' front\n";
    ++arrow;
  }
  // CoM height: the body against the command.
  g << "set output " << quote(dir + "/com_height.png.tmp") << "\n"
    << "set ylabel 'height (m)'\n"
    << "plot " << quote(csv) << " using " << kColT << ":" << kColZ << " with lines lw 2 title 'base height (measured)', "
    << quote(csv) << " using " << kColT << ":(" << r.nominal_height_m << "+$" << kColCom
    << ") with lines dt 2 lw 2 title 'nominal + commanded offset'\n";
  // Speed
  g << "set output " << quote(dir + "/speed.png.tmp") << "\n"
    << "set ylabel 'forward speed (m/s)'\n"
    << "plot " << quote(csv) << " using " << kColT << ":" << kColVx << " with lines lw 1 title 'vx (yaw frame)', "
    << c.commands.vx_mps << " with lines dt 2 title 'commanded', " << r.summary.speed_mps
    << " with lines lw 2 title 'mean after skip'\n";
  // Foot slip
  g << "set output " << quote(dir + "/foot_slip.png.tmp") << "\n"
    << "set ylabel 'slide in current stance (cm)'\n"
    << "plot for [i=0:3] " << quote(csv) << " using " << kColT << ":(column(" << kColSlip
    << "+i)) with lines title word('FL FR RL RR', i+1)\n";
  // Friction: the true effective coefficient under the base and the estimate.
  g << "set output " << quote(dir + "/friction.png.tmp") << "\n"
    << "set ylabel " << quote(std::string("effective friction (") + to_string(c.world.combine) + ")") << "\n"
    << "set yrange [0:*]\n"
    << "plot " << quote(csv) << " using " << kColT << ":" << kColMu << " with lines lw 2 title 'true (under the base)'"
    << (r.estimates_friction ? ", " + quote(csv) + " using " + std::to_string(kColT) + ":" +
                                   std::to_string(kColEstimate) + " with lines lw 1.5 title 'estimate'"
                             : std::string())
    << "\nset yrange [*:*]\n";
  // Heading and path drift (world frame).
  g << "set output " << quote(dir + "/heading.png.tmp") << "\n"
    << "set ylabel 'heading drift (deg)'\nset y2label 'drift from the commanded path (m)'\nset y2tics\n"
    << "plot " << quote(drift_csv) << " using 1:2 axes x1y1 with lines lw 2 title 'heading drift', "
    << quote(drift_csv) << " using 1:4 axes x1y2 with lines lw 2 title 'lateral drift', "
    << quote(drift_csv) << " using 1:($3 - " << std::hypot(c.commands.vx_mps, c.commands.vy_mps)
    << " * ($1 - " << (r.series.empty() ? 0.0 : r.series.front().t_s)
    << ")) axes x1y2 with lines dt 2 lw 1.5 title 'progress minus commanded distance'\n"
    << "unset y2tics\nunset y2label\n";
  // Gait diagram (paper Fig. 5): per foot, desired (upper, light) and measured (lower, dark).
  g << "unset arrow\nunset label\n";
  arrow = 1;
  for (const FloorEvent& e : events) {
    if (e.t_s < g0 || e.t_s > g1) continue;
    g << "set arrow " << arrow++ << " from " << e.t_s << ", graph 0 to " << e.t_s
      << ", graph 1 nohead dt 3 lw 2 lc rgb '#d62728' front\n";
  }
  g << "set output " << quote(dir + "/gait.png.tmp") << "\n"
    << "set title " << quote(std::string("contact sequence, ") + title) << "\n"
    << "set ylabel ''\nset yrange [-0.6:3.6]\nset ytics ('RR' 0, 'RL' 1, 'FR' 2, 'FL' 3)\n"
    << "set xrange [" << g0 << ":" << g1 << "]\n"
    << "dt = " << c.world.dt_s << "\n"
    << "plot for [i=0:3] " << quote(csv) << " using " << kColT << ":(column(" << kColDesired
    << "+i) > 0.5 ? 3-i+0.15 : 1/0):($1-dt):1:(3-i+0.04):(3-i+0.26)"
    << " with boxxyerror fs solid 1.0 noborder lc rgb '#9ecae1' title (i==0 ? 'desired C > 0.5' : ''), "
    << "for [i=0:3] " << quote(csv) << " using " << kColT << ":(column(" << kColContact
    << "+i) > 0.5 ? 3-i-0.15 : 1/0):($1-dt):1:(3-i-0.26):(3-i-0.04)"
    << " with boxxyerror fs solid 1.0 noborder lc rgb '#08519c' title (i==0 ? 'measured F_n > 1 N' : '')\n"
    << "unset output\n";

  write_file_atomic(drift_csv, drift_series(c, r));
  const std::string script_path = dir + "/.plots.gp";
  write_file_atomic(script_path, g.str());
  const std::string cmd = "gnuplot " + quote(script_path) + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) throw std::runtime_error("cannot start gnuplot");
  std::string output;
  char buf[512];
  while (std::fgets(buf, sizeof buf, pipe)) output += buf;
  const int rc = pclose(pipe);
  std::remove(script_path.c_str());
  std::remove(drift_csv.c_str());
  if (rc != 0) throw std::runtime_error("gnuplot failed: " + output);
  for (const char* name : kPlots) {
    const std::string final_path = dir + "/" + name + ".png";
    const std::string tmp = final_path + ".tmp";
    if (std::rename(tmp.c_str(), final_path.c_str()) != 0) {
      throw std::runtime_error("gnuplot did not write " + tmp + (output.empty() ? "" : ": " + output));
    }
  }
}

}  // namespace quadfx::sim
