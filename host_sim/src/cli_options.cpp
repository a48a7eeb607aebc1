// The options quadfx-sim run and quadfx-hil share: one definition (cli_options.hpp).
#include "quadfx/sim/cli_options.hpp"

#include <CLI/CLI.hpp>

#include <stdexcept>

#include "quadfx/sim/friction.hpp"

namespace quadfx::sim {

void add_run_options(CLI::App& app, RunConfig& config, RunCliOptions& o, unsigned groups) {
  fw::Commands& k = config.commands;
  WorldConfig& w = config.world;
  if (groups & kCommandOptions) {
    app.add_option("--gait", o.gait, "gait: pronk, trot, pace, bound")->capture_default_str();
    app.add_option("--vx", k.vx_mps, "forward velocity command, m/s (-3 .. 3)")->capture_default_str();
    app.add_option("--vy", k.vy_mps, "lateral velocity command, m/s (-1 .. 1)")->capture_default_str();
    app.add_option("--wz", k.wz_rad_s, "yaw-rate command, rad/s (-1 .. 1)")->capture_default_str();
    app.add_option("--freq", k.freq_hz, "gait frequency, Hz (1.5 .. 4)")->capture_default_str();
    app.add_option("--duty", k.duty, "stance fraction of the gait cycle")->capture_default_str();
    app.add_option("--swing-height", k.swing_height_m, "swing apex, m (0.03 .. 0.30)")->capture_default_str();
    app.add_option("--com-height", o.com_height, "fixed CoM height offset, m (-0.45 .. 0.10)");
  }
  if (groups & kFloorOptions) {
    app.add_option("--mu", w.mu, "ground friction coefficient (> 0), combined with the foot's 1.0")->capture_default_str();
    app.add_option("--combine", o.combine,
                   "friction combine mode: average (PhysX/Isaac Gym, the paper) or multiply (Coulomb mu)")
        ->capture_default_str();
    app.add_option("--patch", o.patches, "friction patch X0:X1:MU (world x range, m; repeatable)");
    app.add_option("--switch", o.switches, "at time T the floor's mu becomes MU: T:MU (repeatable)");
    app.add_option("--seed", w.seed, "random seed (noise, randomisation)")->capture_default_str();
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
    app.add_option("--seconds", config.seconds, "simulated duration, s")->capture_default_str();
    app.add_option("--skip", config.metrics.skip_s, "seconds skipped before the metrics window")->capture_default_str();
    app.add_option("--start-x", config.reset.x_m, "initial base x, m (for patches)")->capture_default_str();
  }
  if (groups & kFallOptions) {
    app.add_flag("--keep-going", o.keep_going, "keep simulating after a fall (default: stop at the first fall)");
  }
}

void finish_run_options(const RunCliOptions& o, RunConfig& config) {
  fw::Commands& k = config.commands;
  WorldConfig& w = config.world;
  if (!parse_gait(o.gait, k.gait)) {
    throw std::invalid_argument("unknown gait '" + o.gait + "' (known: pronk, trot, pace, bound)");
  }
  if (!parse_combine_mode(o.combine, w.combine)) {
    throw std::invalid_argument("unknown combine mode '" + o.combine + "' (known: average, multiply)");
  }
  for (const std::string& p : o.patches) {
    const auto v = split_colon_numbers(p, "--patch", 3);
    w.patches.push_back(FrictionPatch{static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])});
  }
  for (const std::string& s : o.switches) {
    const auto v = split_colon_numbers(s, "--switch", 2);
    w.switches.push_back(FrictionSwitch{static_cast<float>(v[0]), static_cast<float>(v[1])});
  }
  if (!o.motor_strength.empty()) {
    const auto v = split_colon_numbers(o.motor_strength, "--motor-strength", 2);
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
