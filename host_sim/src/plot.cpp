// PNG plots of a run with gnuplot (gnuplot-nox), called as a subprocess on timeseries.csv.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

#include "quadfx/sim/run.hpp"

namespace quadfx::sim {
namespace {

// timeseries.csv columns (1-based, see timeseries_csv()).
constexpr int kColT = 1, kColZ = 4, kColVx = 8, kColCom = 12;
constexpr int kColDesired = 20, kColContact = 28, kColSlip = 32;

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

}  // namespace

void write_plots(const std::string& dir, const RunConfig& c, const RunResult& r) {
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) {
    throw std::runtime_error("--plot needs gnuplot on PATH (install gnuplot-nox)");
  }
  const std::string csv = dir + "/timeseries.csv";
  const double t_end = r.simulated_s;
  const double g0 = std::min(c.metrics.skip_s, std::max(0.0, t_end - 2.0));
  const double g1 = std::min(t_end, g0 + 2.0);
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
  // CoM height
  g << "set output " << quote(dir + "/com_height.png.tmp") << "\n"
    << "set ylabel 'height (m)'\n"
    << "plot " << quote(csv) << " using " << kColT << ":" << kColZ << " with lines lw 2 title 'base height', "
    << quote(csv) << " using " << kColT << ":(" << r.nominal_height_m << "+$" << kColCom
    << ") with lines dt 2 title 'nominal + commanded offset'\n";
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
  // Gait diagram (paper Fig. 5): per foot, desired (upper, light) and measured (lower, dark).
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
  if (rc != 0) throw std::runtime_error("gnuplot failed: " + output);
  for (const char* name : {"com_height", "speed", "foot_slip", "gait"}) {
    const std::string final_path = dir + "/" + name + ".png";
    const std::string tmp = final_path + ".tmp";
    if (std::rename(tmp.c_str(), final_path.c_str()) != 0) {
      throw std::runtime_error("gnuplot did not write " + tmp + (output.empty() ? "" : ": " + output));
    }
  }
}

}  // namespace quadfx::sim
