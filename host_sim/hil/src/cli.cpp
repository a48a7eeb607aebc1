// The quadfx-hil command line (hil_main), also what `quadfx-sim hil` forwards to.
// quadfx-hil: host-in-the-loop. Starts QEMU with the firmware ELF, connects its UART0 to the
// Bullet simulator over a loopback socket, steps both in lock-step and prints the same
// summary as `quadfx-sim run`, plus the link, safety, profiling and board-vs-host figures.
// The same options as `quadfx-sim run` (the controller is the firmware's), plus the board,
// the firmware and fault injection.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "quadfx/hil/cli.hpp"
#include "quadfx/hil/hil.hpp"
#include "quadfx/sim/friction.hpp"
#include "quadfx/sim/run.hpp"

int quadfx::hil::hil_main(int argc, char** argv) {
  CLI::App app{"quadfx-hil: host-in-the-loop, the firmware in QEMU (or the same loop on the host) against the Bullet simulator"};
  quadfx::hil::HilOptions o;
  auto& c = o.run;
  std::string gait = "trot", combine = "average", out_dir, nan_burst, motor_strength;
  std::vector<std::string> patches, switches;
  std::optional<float> com_height;
  bool json = false, keep_going = false, no_shadow = false;
  bool require_upright = false, require_recovery = false, require_bit_identical = false, skip_missing = false;

  app.add_option("--board", o.board, "board: mps2-an386 (Cortex-M4F), mps2-an500 (Cortex-M7), host (the same loop, in process)")->capture_default_str();
  app.add_option("--controller", o.controller, "firmware controller: adaptive (quadfx-fw: the networks) or reference (quadfx-fw-reference: the reference gait)")->capture_default_str();
  app.add_option("--firmware", o.firmware_elf, "firmware ELF (default: build/cortex-m4/bin/quadfx-fw[-reference].elf for mps2-an386, build/cortex-m7/... for mps2-an500)");
  app.add_option("--qemu", o.qemu, "qemu-system-arm executable")->capture_default_str();
  app.add_option("--icount", o.icount_shift, "QEMU -icount shift (instruction counting; < 0: off)")->capture_default_str();
  app.add_option("--board-log", o.board_log_path, "keep the board's semihosting log in this file");
  app.add_flag("--no-shadow", no_shadow, "do not compare with the host build of the same loop");
  app.add_option("--drop", o.faults.p_drop, "fault injection: probability of dropping a sensor frame")->capture_default_str();
  app.add_option("--corrupt", o.faults.p_corrupt, "fault injection: probability of flipping 1..3 bits of a sensor frame")->capture_default_str();
  app.add_option("--delay", o.faults.p_delay, "fault injection: probability of delivering a sensor frame after its period")->capture_default_str();
  app.add_option("--nan-burst", nan_burst, "fault injection: every sensor value NaN from T for D seconds, T:D");
  app.add_option("--fault-seed", o.faults.seed, "fault injection random seed")->capture_default_str();
  app.add_option("--period-timeout", o.period_timeout_ms, "ms to wait for the board's answer to one period")->capture_default_str();

  app.add_option("--gait", gait, "gait: pronk, trot, pace, bound")->capture_default_str();
  app.add_option("--vx", c.commands.vx_mps, "forward velocity command, m/s (-3 .. 3)")->capture_default_str();
  app.add_option("--vy", c.commands.vy_mps, "lateral velocity command, m/s (-1 .. 1)")->capture_default_str();
  app.add_option("--wz", c.commands.wz_rad_s, "yaw-rate command, rad/s (-1 .. 1)")->capture_default_str();
  app.add_option("--freq", c.commands.freq_hz, "gait frequency, Hz (1.5 .. 4)")->capture_default_str();
  app.add_option("--duty", c.commands.duty, "stance fraction of the gait cycle")->capture_default_str();
  app.add_option("--swing-height", c.commands.swing_height_m, "swing apex, m (0.03 .. 0.30)")->capture_default_str();
  app.add_option("--com-height", com_height, "fixed CoM height offset, m (-0.45 .. 0.10)");
  app.add_option("--mu", c.world.mu, "ground friction coefficient (> 0), combined with the foot's 1.0")->capture_default_str();
  app.add_option("--combine", combine, "friction combine mode: average (PhysX/Isaac Gym, the paper) or multiply (Coulomb mu)")->capture_default_str();
  app.add_option("--patch", patches, "friction patch X0:X1:MU (world x range, m; repeatable)");
  app.add_option("--switch", switches, "at time T the floor's mu becomes MU: T:MU (repeatable)");
  app.add_option("--seed", c.world.seed, "random seed (noise, randomisation)")->capture_default_str();
  app.add_option("--substeps", c.world.substeps, "physics steps per control period")->capture_default_str();
  app.add_option("--solver-iterations", c.world.solver_iterations, "Bullet constraint solver iterations")->capture_default_str();
  app.add_option("--gyro-noise", c.world.randomisation.gyro_noise_rad_s, "IMU angular-velocity noise std, rad/s")->capture_default_str();
  app.add_option("--gravity-noise", c.world.randomisation.gravity_noise, "projected-gravity noise std")->capture_default_str();
  app.add_option("--joint-noise", c.world.randomisation.joint_pos_noise_rad, "joint position noise std, rad")->capture_default_str();
  app.add_option("--joint-vel-noise", c.world.randomisation.joint_vel_noise_rad_s, "joint velocity noise std, rad/s")->capture_default_str();
  app.add_option("--latency", c.world.randomisation.latency_physics_steps, "actuation latency, physics steps")->capture_default_str();
  app.add_option("--motor-strength", motor_strength, "motor strength range MIN:MAX (per joint, drawn per run)");
  app.add_option("--seconds", c.seconds, "simulated duration, s")->capture_default_str();
  app.add_option("--skip", c.metrics.skip_s, "seconds skipped before the metrics window")->capture_default_str();
  app.add_option("--start-x", c.reset.x_m, "initial base x, m (for patches)")->capture_default_str();
  app.add_flag("--keep-going", keep_going, "keep simulating after a fall (default: stop at the first fall)");
  app.add_option("--out", out_dir, "output folder: timeseries.csv, summary.json");
  app.add_flag("--json", json, "print the summary JSON on stdout instead of the table");
  app.add_flag("--require-upright", require_upright, "exit 4 if the robot fell");
  app.add_flag("--require-recovery", require_recovery, "exit 4 unless the board entered damping and came back to run");
  app.add_flag("--require-bit-identical", require_bit_identical,
               "exit 4 unless the network outputs equal the host loop's bit for bit whenever their inputs do");
  app.add_flag("--skip-missing-firmware", skip_missing, "exit 77 (CTest: skipped) when the firmware ELF does not exist");
  CLI11_PARSE(app, argc, argv);
  if (skip_missing && o.board != "host") {
    const std::string elf = o.firmware_elf.empty() ? quadfx::hil::default_firmware_path(o.board, o.controller) : o.firmware_elf;
    if (!std::filesystem::exists(elf)) {
      std::printf("quadfx-hil: %s not built (build the cross preset first): skipped\n", elf.c_str());
      return 77;
    }
  }

  try {
    if (!quadfx::sim::parse_gait(gait, c.commands.gait))
      throw std::invalid_argument("unknown gait '" + gait + "' (known: pronk, trot, pace, bound)");
    if (!quadfx::sim::parse_combine_mode(combine, c.world.combine))
      throw std::invalid_argument("unknown combine mode '" + combine + "' (known: average, multiply)");
    for (const std::string& p : patches) {
      const auto v = quadfx::sim::split_colon_numbers(p, "--patch", 3);
      c.world.patches.push_back(quadfx::sim::FrictionPatch{static_cast<float>(v[0]), static_cast<float>(v[1]),
                                                           static_cast<float>(v[2])});
    }
    for (const std::string& s : switches) {
      const auto v = quadfx::sim::split_colon_numbers(s, "--switch", 2);
      c.world.switches.push_back(quadfx::sim::FrictionSwitch{static_cast<float>(v[0]), static_cast<float>(v[1])});
    }
    if (!motor_strength.empty()) {
      const auto v = quadfx::sim::split_colon_numbers(motor_strength, "--motor-strength", 2);
      c.world.randomisation.motor_strength_min = static_cast<float>(v[0]);
      c.world.randomisation.motor_strength_max = static_cast<float>(v[1]);
    }
    if (!nan_burst.empty()) {
      const auto v = quadfx::sim::split_colon_numbers(nan_burst, "--nan-burst", 2);
      if (v[0] < 0.0 || v[1] <= 0.0) throw std::invalid_argument("--nan-burst '" + nan_burst + "': need T >= 0 and D > 0");
      o.faults.nan_burst_start_s = v[0];
      o.faults.nan_burst_duration_s = v[1];
    }
    if (com_height) {
      c.controller_options.com_height_offset_m = *com_height;
      c.commands.com_height_offset_m = *com_height;
    }
    c.stop_on_fall = !keep_going;
    c.record = !out_dir.empty();
    o.shadow = !no_shadow;
    if (!out_dir.empty()) std::filesystem::create_directories(out_dir);

    const quadfx::hil::HilResult r = quadfx::hil::run_hil(o);
    const nlohmann::json summary = quadfx::hil::hil_json(o, r);
    if (!out_dir.empty()) {
      quadfx::sim::write_file_atomic(out_dir + "/timeseries.csv", quadfx::sim::timeseries_csv(r.run));
      quadfx::sim::write_file_atomic(out_dir + "/summary.json", summary.dump(2) + "\n");
      if (!r.board_log.empty()) quadfx::sim::write_file_atomic(out_dir + "/board.log", r.board_log);
    }
    if (json) {
      std::cout << summary.dump(2) << "\n";
    } else {
      std::cout << quadfx::hil::format_hil_report(o, r);
    }
    // Non-zero when the board accepted a corrupted frame or did not end cleanly.
    if (r.faults.corrupted_accepted != 0) {
      std::fprintf(stderr, "quadfx-hil: error: the board used %llu corrupted sensor frames\n",
                   static_cast<unsigned long long>(r.faults.corrupted_accepted));
      return 3;
    }
    if (o.board != "host" && r.board_exit_status != 0) {
      std::fprintf(stderr, "quadfx-hil: error: the board exited with status %d; its log:\n%s\n", r.board_exit_status,
                   r.board_log.c_str());
      return 3;
    }
    int status = 0;
    if (require_upright && r.run.summary.falls != 0) {
      std::fprintf(stderr, "quadfx-hil: check failed: the robot fell\n");
      status = 4;
    }
    if (require_recovery && (r.damping_periods == 0 || !r.recovered_after_damping)) {
      std::fprintf(stderr, "quadfx-hil: check failed: %s\n",
                   r.damping_periods == 0 ? "the board never entered damping" : "the board did not recover from damping");
      status = 4;
    }
    if (require_bit_identical) {
      const auto& sh = r.shadow;
      if (!sh.enabled || sh.policy_steps == 0 || sh.action_mismatch_same_input != 0 ||
          sh.observation_crc_mismatches == sh.policy_steps) {
        std::fprintf(stderr,
                     "quadfx-hil: check failed: network outputs vs host loop: %llu differ given identical inputs, "
                     "%llu of %llu policy steps had different inputs\n",
                     static_cast<unsigned long long>(sh.action_mismatch_same_input),
                     static_cast<unsigned long long>(sh.observation_crc_mismatches),
                     static_cast<unsigned long long>(sh.policy_steps));
        status = 4;
      }
    }
    return status;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "quadfx-hil: error: %s\n", e.what());
    return 2;
  }
}
