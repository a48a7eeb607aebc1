// The options quadfx-sim run and quadfx-hil share: one definition (cli_options.hpp).
#include "quadfx/sim/cli_options.hpp"

#include <CLI/CLI.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "quadfx/fw/command_limits.hpp"

#include "quadfx/sim/friction.hpp"

namespace quadfx::sim {

namespace {
/// An option's text must hold a value: CLI11 reads "" as 0 for a number.
const CLI::Validator kNonEmpty(
    [](std::string& text) { return text.find_first_not_of(" \t") == std::string::npos ? std::string("empty value") : std::string(); },
    "", "non-empty");
/// --seed: an unsigned number (CLI11 would wrap -1 to 2^64 - 1).
const CLI::Validator kUnsignedText(
    [](std::string& text) {
      return text.empty() || text.find_first_not_of("0123456789") != std::string::npos
                 ? std::string("not a non-negative integer: '" + text + "'")
                 : std::string();
    },
    "", "unsigned");
}  // namespace

void add_run_options(CLI::App& app, RunConfig& config, RunCliOptions& o, unsigned groups) {
  fw::Commands& k = config.commands;
  WorldConfig& w = config.world;
  if (groups & kCommandOptions) {
    app.add_option("--gait", o.gait, "gait: pronk, trot, pace, bound")->capture_default_str();
    app.add_option("--vx", k.vx_mps, "forward velocity command, m/s (-3 .. 3)")->check(kNonEmpty)->capture_default_str();
    app.add_option("--vy", k.vy_mps, "lateral velocity command, m/s (-1 .. 1)")->check(kNonEmpty)->capture_default_str();
    app.add_option("--wz", k.wz_rad_s, "yaw-rate command, rad/s (-1 .. 1)")->check(kNonEmpty)->capture_default_str();
    app.add_option("--freq", k.freq_hz, "gait frequency, Hz (1.5 .. 4)")->check(kNonEmpty)->capture_default_str();
    app.add_option("--duty", k.duty, "stance fraction of the gait cycle")->check(kNonEmpty)->capture_default_str();
    app.add_option("--swing-height", k.swing_height_m, "swing apex, m (0.03 .. 0.30)")->check(kNonEmpty)->capture_default_str();
    app.add_option("--com-height", o.com_height,
                   "fixed CoM height offset, m (-0.12 .. 0.05: what the body reaches; learned controllers were "
                   "trained on -0.10 .. 0.03)")
        ->check(kNonEmpty);
  }
  if (groups & kFloorOptions) {
    app.add_option("--mu", w.mu, "ground friction coefficient (> 0), combined with the foot's 1.0")->check(kNonEmpty)->capture_default_str();
    app.add_option("--combine", o.combine,
                   "friction combine mode: average (PhysX/Isaac Gym, the paper) or multiply (Coulomb mu)")
        ->capture_default_str();
    app.add_option("--patch", o.patches, "friction patch X0:X1:MU (world x range, m; repeatable)");
    app.add_option("--switch", o.switches, "at time T the floor's mu becomes MU: T:MU (repeatable)");
    app.add_option("--seed", w.seed, "random seed (noise, randomisation)")->check(kUnsignedText)->capture_default_str();
  }
  if (groups & kPhysicsOptions) {
    app.add_option("--substeps", w.substeps, "physics steps per control period")->capture_default_str();
    app.add_option("--solver-iterations", w.solver_iterations, "Bullet constraint solver iterations")->capture_default_str();
  }
  if (groups & kSensorActuatorOptions) {
    Randomisation& r = w.randomisation;
    app.add_option("--gyro-noise", r.gyro_noise_rad_s, "IMU angular-velocity noise std, rad/s")->capture_default_str();
    app.add_option("--gravity-noise", r.gravity_noise, "projected-gravity noise std")->capture_default_str();
    app.add_option("--joint-noise", r.joint_pos_noise_rad, "joint position noise std, rad")->capture_default_str();
    app.add_option("--joint-vel-noise", r.joint_vel_noise_rad_s, "joint velocity noise std, rad/s")->capture_default_str();
    app.add_option("--latency", r.latency_physics_steps, "actuation latency, physics steps")->capture_default_str();
    app.add_option("--motor-strength", o.motor_strength, "motor strength range MIN:MAX (per joint, drawn per run)");
  }
  if (groups & kEpisodeOptions) {
    app.add_option("--seconds", config.seconds, "simulated duration, s")->check(kNonEmpty)->capture_default_str();
    o.skip_option =
        app.add_option("--skip", config.metrics.skip_s, "seconds skipped before the metrics window (< --seconds)")
            ->check(kNonEmpty)
            ->capture_default_str();
    app.add_option("--start-x", config.reset.x_m, "initial base x, m (for patches)")->check(kNonEmpty)->capture_default_str();
  }
  if (groups & kFallOptions) {
    app.add_flag("--keep-going", o.keep_going, "keep simulating after a fall (default: stop at the first fall)");
  }
}

void check_option(const std::string& option, double value, double lo, double hi, bool lo_open, const std::string& what,
                  const std::string& unit) {
  const bool ok = std::isfinite(value) && (lo_open ? value > lo : value >= lo) && value <= hi;
  if (ok) return;
  std::ostringstream range;
  range << (what.empty() ? "it" : what) << " must be ";
  if (lo_open) range << "> " << lo << " and at most " << hi;
  else range << "in " << lo << " .. " << hi;
  if (!unit.empty()) range << " " << unit;
  std::ostringstream m;
  m << option << " " << value << ": ";
  if (!std::isfinite(value)) m << "not a finite number (" << range.str() << ")";
  else m << range.str();
  throw std::invalid_argument(m.str());
}

namespace {

/// The world's friction coefficients: positive, and no more than a rubber-on-rubber 10.
constexpr double kMaxMu = 10.0;

/// Every numeric option of the shared set, by its name: finite, in range, consistent.
void check_run_options(const RunCliOptions& o, const RunConfig& c) {
  const fw::Commands& k = c.commands;
  const fw::CommandTable& L = fw::kCommandLimits;
  const auto table = [](const char* option, float x, const fw::CommandRange& r, const char* what, const char* unit) {
    check_option(option, x, r.min, r.max, false, what, unit);
  };
  table("--vx", k.vx_mps, L.vx_mps, "vx", "m/s");
  table("--vy", k.vy_mps, L.vy_mps, "vy", "m/s");
  table("--wz", k.wz_rad_s, L.wz_rad_s, "wz", "rad/s");
  table("--freq", k.freq_hz, L.freq_hz, "gait frequency", "Hz");
  table("--duty", k.duty, L.duty, "duty", "");
  table("--swing-height", k.swing_height_m, L.swing_height_m, "swing height", "m");
  // The firmware accepts Table 2's -0.45 .. +0.10 m; the Go1-class body stands at 0.30 m and
  // reaches about 0.18 .. 0.35 m (below -0.12 the thighs meet the calves; at +0.05 the knees are
  // straight), so an offset outside that is refused rather than silently missed.
  if (o.com_height) check_option("--com-height", *o.com_height, kReachableComOffsetMin, kReachableComOffsetMax, false,
                                 "the CoM height offset the body can reach", "m");
  const WorldConfig& w = c.world;
  check_option("--mu", w.mu, 0.0, kMaxMu, true, "mu");
  check_option("--dt", w.dt_s, 0.0, static_cast<double>(0.05f), true, "the control period", "s");  // quadfx-sim only
  check_option("--substeps", w.substeps, 1, 64, false, "substeps");
  check_option("--solver-iterations", w.solver_iterations, 1, 1000, false, "solver iterations");
  const Randomisation& r = w.randomisation;
  check_option("--gyro-noise", r.gyro_noise_rad_s, 0.0, 10.0, false, "the noise std", "rad/s");
  check_option("--gravity-noise", r.gravity_noise, 0.0, 1.0, false, "the noise std");
  check_option("--joint-noise", r.joint_pos_noise_rad, 0.0, 1.0, false, "the noise std", "rad");
  check_option("--joint-vel-noise", r.joint_vel_noise_rad_s, 0.0, 100.0, false, "the noise std", "rad/s");
  check_option("--latency", r.latency_physics_steps, 0, Randomisation::kMaxLatencySteps, false, "latency",
               "physics steps");
  check_option("--seconds", c.seconds, 0.0, 3600.0, true, "duration", "s");
  check_option("--skip", c.metrics.skip_s, 0.0, 3600.0, false, "evaluation skip", "s");
  if (o.skip_option && o.skip_option->count() > 0 && !(c.metrics.skip_s < c.seconds)) {
    std::ostringstream m;
    m << "--skip " << c.metrics.skip_s << ": must be shorter than --seconds " << c.seconds
      << " (the metrics window would be empty)";
    throw std::invalid_argument(m.str());
  }
  check_option("--start-x", c.reset.x_m, -1000.0, 1000.0, false, "start x", "m");
}

}  // namespace

void finish_run_options(const RunCliOptions& o, RunConfig& config) {
  fw::Commands& k = config.commands;
  WorldConfig& w = config.world;
  check_run_options(o, config);
  if (!parse_gait(o.gait, k.gait)) {
    throw std::invalid_argument("unknown gait '" + o.gait + "' (known: pronk, trot, pace, bound)");
  }
  if (!parse_combine_mode(o.combine, w.combine)) {
    throw std::invalid_argument("unknown combine mode '" + o.combine + "' (known: average, multiply)");
  }
  for (const std::string& p : o.patches) {
    const auto v = split_colon_numbers(p, "--patch", 3);
    check_option("--patch " + p + ": X0", v[0], -1000.0, 1000.0, false, "X0", "m");
    check_option("--patch " + p + ": X1", v[1], v[0], 1000.0, true, "X1", "m");
    check_option("--patch " + p + ": MU", v[2], 0.0, kMaxMu, true, "mu");
    w.patches.push_back(FrictionPatch{static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])});
  }
  for (const std::string& s : o.switches) {
    const auto v = split_colon_numbers(s, "--switch", 2);
    check_option("--switch " + s + ": T", v[0], 0.0, 3600.0, false, "T", "s");
    check_option("--switch " + s + ": MU", v[1], 0.0, kMaxMu, true, "mu");
    if (!(v[0] < config.seconds)) {
      std::ostringstream m;
      m << "--switch " << s << ": T " << v[0] << " s is not before the end of the run (--seconds " << config.seconds
        << "): the switch would never happen";
      throw std::invalid_argument(m.str());
    }
    w.switches.push_back(FrictionSwitch{static_cast<float>(v[0]), static_cast<float>(v[1])});
  }
  if (!o.motor_strength.empty()) {
    const auto v = split_colon_numbers(o.motor_strength, "--motor-strength", 2);
    check_option("--motor-strength " + o.motor_strength + ": MIN", v[0], 0.0, 10.0, true, "MIN");
    check_option("--motor-strength " + o.motor_strength + ": MAX", v[1], v[0], 10.0, false, "MAX");
    w.randomisation.motor_strength_min = static_cast<float>(v[0]);
    w.randomisation.motor_strength_max = static_cast<float>(v[1]);
  }
  // The controller holds the fixed height (policy); the commands carry it for the others.
  if (o.com_height) {
    config.controller_options.com_height_offset_m = *o.com_height;
    k.com_height_offset_m = *o.com_height;
  }
  config.stop_on_fall = !o.keep_going;
  const std::string problem = validate(config);
  if (!problem.empty()) throw std::invalid_argument(problem);
}

}  // namespace quadfx::sim
