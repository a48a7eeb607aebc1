// quadfx-sim as a user runs it: clear errors with a non-zero exit, complete outputs.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <exception>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#ifndef QUADFX_SIM_EXE
#error "QUADFX_SIM_EXE must name the quadfx-sim executable"
#endif

namespace {

struct Outcome {
  int exit_code = -1;
  std::string out;  // stdout and stderr
};

Outcome run_exe(const std::string& exe, const std::string& args, bool with_stderr = true) {
  const std::string cmd = exe + " " + args + (with_stderr ? " 2>&1" : " 2>/dev/null");
  Outcome o;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return o;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe)) o.out += buf;
  const int status = pclose(pipe);
  o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return o;
}

Outcome run(const std::string& args, bool with_stderr = true) { return run_exe(QUADFX_SIM_EXE, args, with_stderr); }

std::filesystem::path temp_dir(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() / ("quadfx_sim_cli_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  return p;
}

void expect_error_raw(const std::string& args, const std::string& message) {
  const Outcome o = run(args);
  EXPECT_NE(o.exit_code, 0) << args;
  EXPECT_NE(o.out.find(message), std::string::npos) << args << " printed: " << o.out;
}

void expect_error(const std::string& args, const std::string& message) {
  expect_error_raw("run --controller stand --seconds 1 " + args, message);
}

// The figure `quadfx-sim bench` prints for one controller ("closed loop per core, NAME : Nx
// real time"); -1 when the line is missing or has no number.
double bench_real_time_factor(const std::string& out, const std::string& controller) {
  const std::string key = "closed loop per core, " + controller;
  const std::size_t at = out.find(key);
  if (at == std::string::npos) return -1.0;
  const std::size_t colon = out.find(':', at);
  const std::size_t x = out.find("x real time", colon);
  if (colon == std::string::npos || x == std::string::npos || x > out.find('\n', at)) return -1.0;
  try {
    return std::stod(out.substr(colon + 1, x - colon - 1));
  } catch (const std::exception&) {
    return -1.0;
  }
}

TEST(Cli, BenchPrintsTheClosedLoopPerCoreForReferenceAndPolicy) {
  const Outcome o = run("bench --vx 1.0 --seconds 1", false);
  ASSERT_EQ(o.exit_code, 0) << o.out;
  // Any working build runs the loop faster than real time; a broken loop (no figure, a
  // crash, a fall on every period) does not print a positive finite factor.
  const double reference = bench_real_time_factor(o.out, "reference");
  EXPECT_GT(reference, 1.0) << o.out;
  EXPECT_LT(reference, 1e6) << o.out;
  const bool networks = run("controllers").out.find("trained 'policy'") != std::string::npos;
  if (networks) {
    const double policy = bench_real_time_factor(o.out, "policy");
    EXPECT_GT(policy, 1.0) << o.out;
    EXPECT_LT(policy, 1e6) << o.out;
  }
  EXPECT_NE(o.out.find("0 falls"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("narrow phase of every pair"), std::string::npos) << o.out;
  expect_error_raw("bench --seconds 0", "--seconds");
}

TEST(Cli, RejectsBadValuesNamingThem) {
  expect_error("--gait gallop", "unknown gait 'gallop'");
  expect_error("--mu 0", "mu must be > 0");
  expect_error("--mu -0.5", "mu must be > 0");
  expect_error("--freq 5", "gait frequency must be in 1.5 .. 4 Hz");
  expect_error("--freq 1.2", "gait frequency must be in 1.5 .. 4 Hz");
  expect_error_raw("run --controller stand --seconds -3", "duration must be");
  expect_error_raw("run --controller stand --seconds 0", "duration must be");
  expect_error_raw("run --controller nope --seconds 1", "unknown controller 'nope'");
  expect_error("--combine max", "unknown combine mode 'max'");
  expect_error("--patch 1:2", "expected 3 numbers");
  expect_error("--patch 1:x:0.5", "'x' is not a number");
  expect_error("--plot", "--plot needs --out");
}

// Values CLI11 would have taken silently: "" as 0, -1 wrapped to 2^64 - 1, a switch after the
// run's end, a CoM offset the body cannot reach. Each exits 2 naming the option.
TEST(Cli, RefusesValuesThatWouldBeTakenSilently) {
  const std::pair<const char*, const char*> cases[] = {
      {"--vx ''", "--vx: empty value"},
      {"--com-height ''", "--com-height: empty value"},
      {"--seed -1", "--seed: not a non-negative integer: '-1'"},
      {"--switch 1:0.2", "--switch 1:0.2: T 1 s is not before the end of the run (--seconds 1)"},
      {"--switch 5:0.2", "the switch would never happen"},
      {"--com-height -0.45", "--com-height -0.45: the CoM height offset the body can reach must be in -0.12 .. 0.05 m"},
      {"--com-height 0.08", "--com-height 0.08"},
  };
  for (const auto& [args, message] : cases) {
    const Outcome o = run(std::string("run --controller stand --seconds 1 ") + args);
    EXPECT_EQ(o.exit_code, 2) << args << ": " << o.out;
    EXPECT_NE(o.out.find(message), std::string::npos) << args << " printed: " << o.out;
  }
  EXPECT_EQ(run("run --controller stand --seconds 1 --com-height -0.12 --switch 0.5:0.2").exit_code, 0);
  EXPECT_EQ(run("run --controller stand --seconds 1 --com-height 0.05").exit_code, 0);  // both ends of the help's range
}

// A run that ends before the evaluation window opens (here: 1 s against the default 2 s skip)
// says so: evaluation_window_reached false in the JSON, "no metrics" instead of the figures in
// the table; with the window reached, the world-frame figures lead summary.json.
TEST(Cli, RunThatNeverReachesTheWindowSaysSo) {
  const Outcome j = run("run --controller reference --vx 0.5 --seconds 1 --json", false);
  ASSERT_EQ(j.exit_code, 0) << j.out;
  const auto s = nlohmann::json::parse(j.out);
  EXPECT_EQ(s["evaluation_window_reached"], false);
  EXPECT_EQ(s["falls"], 0);
  const Outcome t = run("run --controller reference --vx 0.5 --seconds 1");
  EXPECT_NE(t.out.find("no metrics       the run ended at 1.00 s, before the evaluation window opened at 2.00 s"),
            std::string::npos) << t.out;
  EXPECT_EQ(t.out.find("foot slip"), std::string::npos) << t.out;

  const Outcome ok = run("run --controller reference --vx 0.5 --seconds 3 --json", false);
  ASSERT_EQ(ok.exit_code, 0) << ok.out;
  EXPECT_EQ(ok.out.find("{\n  \"progress_pct\": "), 0u) << ok.out.substr(0, 200);
  const auto so = nlohmann::json::parse(ok.out);
  EXPECT_EQ(so["evaluation_window_reached"], true);
  EXPECT_TRUE(so["speed_mps"].is_number());
  EXPECT_TRUE(so["touchdown_lag_mean_ms"].is_number());
  // The trot's every foot touches down in the 1 s window: a mean per foot, and the worst of them.
  ASSERT_EQ(so["touchdown_lag_foot_mean_ms"].size(), 4u) << so.dump();
  double worst = 0.0;
  for (int f = 0; f < 4; ++f) {
    EXPECT_TRUE(so["touchdown_lag_foot_mean_ms"][f].is_number()) << f;
    EXPECT_GT(so["touchdowns_foot"][f].get<int>(), 0) << f;
    const double m = so["touchdown_lag_foot_mean_ms"][f].get<double>();
    if (std::fabs(m) > std::fabs(worst)) worst = m;
  }
  EXPECT_DOUBLE_EQ(so["touchdown_lag_worst_foot_ms"].get<double>(), worst);
  EXPECT_NE(ok.out.find("\"touchdowns_foot\""), std::string::npos);
}

TEST(Cli, HelpListsTheOptions) {
  const Outcome o = run("run --help");
  EXPECT_EQ(o.exit_code, 0);
  for (const char* opt : {"--controller", "--gait", "--vx", "--mu", "--combine", "--patch", "--switch", "--out", "--plot", "--json"}) {
    EXPECT_NE(o.out.find(opt), std::string::npos) << opt;
  }
}

TEST(Cli, RunWritesCsvAndSummaryAndPrintsJson) {
  const auto dir = temp_dir("run");
  const Outcome o = run("run --controller stand --seconds 3 --mu 0.4 --combine multiply --patch 5:6:0.2 --out " +
                            dir.string() + " --json",
                        false);
  ASSERT_EQ(o.exit_code, 0) << o.out;
  const auto printed = nlohmann::json::parse(o.out);
  std::ifstream f(dir / "summary.json");
  ASSERT_TRUE(f.good());
  const auto saved = nlohmann::json::parse(f);
  for (const char* key : {"speed_mps", "slip_cm_mean", "slip_cm_std", "com_height_change_m", "contact_agreement",
                          "falls", "effective_mu", "vy_error_rms_mps", "yaw_rate_error_rms_rad_s", "combine"}) {
    EXPECT_TRUE(saved.contains(key)) << key;
  }
  EXPECT_EQ(saved["speed_mps"], printed["speed_mps"]);
  EXPECT_DOUBLE_EQ(saved["effective_mu"].get<double>(), 0.4);
  EXPECT_EQ(saved["combine"], "multiply");
  EXPECT_DOUBLE_EQ(saved["patches"][0]["effective_mu"].get<double>(), 0.2);
  EXPECT_EQ(saved["falls"], 0);
  // The stand controller has no networks and no friction estimate.
  EXPECT_EQ(saved["float_inference"], false);
  for (const char* key : {"friction_estimate_mean", "friction_estimate_last", "decision_com_height_offset_m_mean"}) {
    ASSERT_TRUE(saved.contains(key)) << key;
    EXPECT_TRUE(saved[key].is_null()) << key;
  }
  std::ifstream csv(dir / "timeseries.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t_s,x_m,y_m,z_m", 0), 0u);
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 600);  // 3 s at 200 Hz
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    EXPECT_NE(e.path().extension(), ".tmp") << "left behind: " << e.path();
  }
  std::filesystem::remove_all(dir);
}

TEST(Cli, SeedsPoolTheMetrics) {
  const Outcome o = run("run --controller stand --seconds 3 --seeds 3 --gyro-noise 0.05 --json", false);
  ASSERT_EQ(o.exit_code, 0) << o.out;
  const auto j = nlohmann::json::parse(o.out);
  EXPECT_EQ(j["seeds"], 3);
  ASSERT_EQ(j["per_seed"].size(), 3u);
  EXPECT_EQ(j["per_seed"][2]["seed"], 3);
  EXPECT_EQ(j["physics_steps"], 3 * 600);
  EXPECT_NEAR(j["simulated_s"].get<double>(), 9.0, 1e-9);
  expect_error("--seeds 0", "--seeds must be 1 .. 1000");
  // The printed table: the seeds' line with the worst seed's figures, rounded as the rest.
  const Outcome t = run("run --controller stand --seconds 3 --seeds 3 --gyro-noise 0.05");
  ASSERT_EQ(t.exit_code, 0) << t.out;
  char worst[160];
  std::snprintf(worst, sizeof worst, "worst seed: heading drift %.1f deg, lateral drift %.2f m, progress %.1f%%",
                j["heading_drift_abs_max_deg"].get<double>(), j["lateral_drift_abs_max_m"].get<double>(),
                j["progress_pct_min"].get<double>());
  EXPECT_NE(t.out.find(std::string("  seeds            3 (1 .. 3), pooled; speed std over seeds ")), std::string::npos) << t.out;
  EXPECT_NE(t.out.find(worst), std::string::npos) << worst << "\n" << t.out;
}

TEST(Cli, PlotWritesTheFourPngs) {
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) GTEST_SKIP() << "gnuplot not installed";
  const auto dir = temp_dir("plot");
  const Outcome o = run("run --controller stand --seconds 3 --out " + dir.string() + " --plot");
  ASSERT_EQ(o.exit_code, 0) << o.out;
  EXPECT_NE(o.out.find("effective mu 1.000"), std::string::npos) << o.out;
  for (const char* png : {"com_height.png", "speed.png", "foot_slip.png", "gait.png"}) {
    EXPECT_GT(std::filesystem::file_size(dir / png), 1000u) << png;
  }
  std::filesystem::remove_all(dir);
}

#if defined(QUADFX_HIL_EXE)
// quadfx-sim run and quadfx-hil declare the world and command options once
// (quadfx/sim/cli_options.hpp): the same help line in both, the same reason for a bad value.

// The text after "<tool>: error: " up to the end of that line; empty when there is none.
std::string error_reason(const std::string& out, const std::string& tool) {
  const std::string tag = tool + ": error: ";
  const std::size_t at = out.find(tag);
  if (at == std::string::npos) return {};
  const std::size_t from = at + tag.size();
  return out.substr(from, out.find('\n', from) - from);
}

// The help line of an option ("  --mu FLOAT=1   ground friction ..."); empty when absent.
std::string help_line(const std::string& help, const std::string& option) {
  std::istringstream in(help);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("  " + option + " ", 0) == 0 || line == "  " + option) return line;
  }
  return {};
}

TEST(Cli, SimAndHilRejectBadOptionsWithTheSameMessage) {
  for (const std::string bad : {"--patch 1:2", "--patch 1:x:0.5", "--patch 1:2:0.5:4", "--combine max",
                                "--combine Average", "--switch 3", "--motor-strength 0.9", "--gait gallop",
                                "--freq 5"}) {
    const Outcome sim = run("run --controller stand --seconds 1 " + bad);
    const Outcome hil = run_exe(QUADFX_HIL_EXE, "--board host --controller reference --seconds 1 " + bad);
    EXPECT_EQ(sim.exit_code, 2) << bad << ": " << sim.out;
    EXPECT_EQ(hil.exit_code, 2) << bad << ": " << hil.out;
    const std::string reason = error_reason(sim.out, "quadfx-sim");
    EXPECT_FALSE(reason.empty()) << bad << ": " << sim.out;
    EXPECT_EQ(reason, error_reason(hil.out, "quadfx-hil")) << bad << ": " << hil.out;
  }
  EXPECT_EQ(error_reason(run("run --controller stand --combine max").out, "quadfx-sim"),
            "unknown combine mode 'max' (known: average, multiply)");
  EXPECT_EQ(error_reason(run("run --controller stand --patch 1:2").out, "quadfx-sim"),
            "--patch '1:2': expected 3 numbers separated by ':'");
}

// quadfx-hil prints the same summary: the inference mode and, for the adaptive firmware, the
// friction estimate it sent in its Telemetry frames.
TEST(Cli, HilSummaryCarriesTheDecisionLayer) {
  const Outcome ref = run_exe(QUADFX_HIL_EXE, "--board host --controller reference --vx 0.5 --seconds 1 --skip 0.5 --json", false);
  ASSERT_EQ(ref.exit_code, 0) << ref.out;
  const auto jr = nlohmann::json::parse(ref.out);
  EXPECT_EQ(jr["float_inference"], false);
  EXPECT_TRUE(jr["friction_estimate_mean"].is_null());
  EXPECT_TRUE(jr["decision_com_height_offset_m_mean"].is_null());
  const Outcome table = run_exe(QUADFX_HIL_EXE, "--board host --controller reference --vx 0.5 --seconds 1 --skip 0.5");
  EXPECT_NE(table.out.find("friction est     none"), std::string::npos) << table.out;

  const Outcome ad = run_exe(QUADFX_HIL_EXE, "--board host --controller adaptive --vx 1.0 --freq 3 --seconds 3 --skip 1 "
                                             "--keep-going --json");
  if (ad.out.find("no networks") != std::string::npos) GTEST_SKIP() << "no adaptive controller in this build";
  ASSERT_EQ(ad.exit_code, 0) << ad.out;
  const auto ja = nlohmann::json::parse(ad.out);
  EXPECT_EQ(ja["float_inference"], false);
  ASSERT_TRUE(ja["friction_estimate_mean"].is_number()) << ad.out;
  EXPECT_GE(ja["friction_estimate_mean"].get<double>(), 0.0);  // AdaptiveConfig clamps to 0 .. 2
  EXPECT_LE(ja["friction_estimate_mean"].get<double>(), 2.0);
  EXPECT_GE(ja["friction_estimate_last"].get<double>(), 0.0);
  EXPECT_LE(ja["friction_estimate_last"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(ja["decision_com_height_offset_m_mean"].get<double>(), ja["com_height_change_m"].get<double>());
}

TEST(Cli, SimAndHilShareTheHelpOfTheWorldOptions) {
  const Outcome sim = run("run --help");
  const Outcome hil = run_exe(QUADFX_HIL_EXE, "--help");
  ASSERT_EQ(sim.exit_code, 0);
  ASSERT_EQ(hil.exit_code, 0);
  for (const char* opt : {"--gait", "--vx", "--vy", "--wz", "--freq", "--duty", "--swing-height", "--com-height", "--mu",
                          "--combine", "--patch", "--switch", "--seed", "--substeps", "--solver-iterations",
                          "--gyro-noise", "--gravity-noise", "--joint-noise", "--joint-vel-noise", "--latency",
                          "--motor-strength", "--seconds", "--skip", "--start-x", "--keep-going"}) {
    const std::string line = help_line(sim.out, opt);
    EXPECT_FALSE(line.empty()) << opt << " missing from quadfx-sim run --help";
    EXPECT_EQ(line, help_line(hil.out, opt)) << opt;
  }
  // The simulator's own options stay its own.
  for (const char* opt : {"--controller", "--float", "--weights", "--dt", "--no-joint-limits{false}", "--seeds", "--plot"}) {
    EXPECT_FALSE(help_line(sim.out, opt).empty()) << opt;
  }
  for (const char* opt : {"--float", "--weights", "--dt", "--no-joint-limits{false}", "--seeds", "--plot"}) {
    EXPECT_TRUE(help_line(hil.out, opt).empty()) << opt << " is not an option of quadfx-hil";
  }
}
#endif

}  // namespace
