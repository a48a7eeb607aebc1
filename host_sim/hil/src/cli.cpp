// The quadfx-hil command line (hil_main), also what `quadfx-sim hil` forwards to.
// quadfx-hil: host-in-the-loop. Starts QEMU with the firmware ELF, connects its UART0 to the
// Bullet simulator over a loopback socket, steps both in lock-step and prints the same
// summary as `quadfx-sim run`, plus the link, safety, profiling and board-vs-host figures.
// The same world, command and episode options as `quadfx-sim run`, from the one definition in
// quadfx/sim/cli_options.hpp (the controller is the firmware's), plus the board, the firmware
// and fault injection.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include "quadfx/hil/board.hpp"
#include "quadfx/hil/cli.hpp"
#include "quadfx/hil/hil.hpp"
#include "quadfx/sim/cli_options.hpp"
#include "quadfx/sim/run.hpp"

int quadfx::hil::hil_main(int argc, char** argv) {
  CLI::App app{"quadfx-hil: host-in-the-loop, the firmware in QEMU (or the same loop on the host) against the Bullet simulator"};
  // On the heap: with HilOptions on the stack GCC 12 -O3 reports a false -Wmaybe-uninitialized
  // in its inlined constructor's unwinding path.
  const auto owned = std::make_unique<quadfx::hil::HilOptions>();
  quadfx::hil::HilOptions& o = *owned;
  auto& c = o.run;
  quadfx::sim::RunCliOptions shared;
  std::string out_dir, nan_burst;
  bool json = false, no_shadow = false;
  bool require_upright = false, require_recovery = false, require_bit_identical = false, skip_missing = false;

  app.add_option("--board", o.board, "board: mps2-an386 (Cortex-M4F), mps2-an500 (Cortex-M7), netduinoplus2 (STM32F405, Cortex-M4F), host (the same loop, in process)")->capture_default_str();
  app.add_option("--controller", o.controller, "firmware controller: adaptive (quadfx-fw: the networks) or reference (quadfx-fw-reference: the reference gait)")->capture_default_str();
  app.add_option("--firmware", o.firmware_elf, "firmware ELF (default: build/cortex-m4/bin/quadfx-fw[-reference].elf for mps2-an386, build/cortex-m7/... for mps2-an500, build/cortex-m4-stm32/... for netduinoplus2)");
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

  // The world, command and episode options quadfx-sim run has too (quadfx/sim/cli_options.hpp).
  quadfx::sim::add_run_options(app, c, shared);
  app.add_option("--out", out_dir, "output folder: timeseries.csv, summary.json");
  app.add_flag("--json", json, "print the summary JSON on stdout instead of the table");
  bool replay = false;
  double replay_fps = quadfx::sim::kReplayDefaultFps;
  app.add_flag("--replay", replay, "write --out/replay.qfxr for the 3D viewer (quadfx-sim view DIR)");
  app.add_option("--replay-fps", replay_fps, "replay frames per second (divides the control rate)")->capture_default_str();
  app.add_flag("--require-upright", require_upright, "exit 4 if the robot fell");
  app.add_flag("--require-recovery", require_recovery,
               "exit 4 unless the board entered a failsafe rung (stance or damping) and came back to run");
  app.add_flag("--require-bit-identical", require_bit_identical,
               "exit 4 unless the network outputs equal the host loop's bit for bit whenever their inputs do");
  app.add_flag("--skip-missing-firmware", skip_missing, "exit 77 (CTest: skipped) when the firmware ELF does not exist");
  // Exit status of a bad command line: 2, naming the option (CLI11's own codes are 100+).
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  if (skip_missing && o.board != "host") {
    const std::string elf = o.firmware_elf.empty() ? quadfx::hil::default_firmware_path(o.board, o.controller) : o.firmware_elf;
    if (!std::filesystem::exists(elf)) {
      std::printf("quadfx-hil: %s not built (build the cross preset first): skipped\n", elf.c_str());
      return 77;
    }
  }

  try {
    quadfx::sim::finish_run_options(shared, c);
    using quadfx::sim::check_option;
    check_option("--drop", o.faults.p_drop, 0.0, 1.0, false, "a probability");
    check_option("--corrupt", o.faults.p_corrupt, 0.0, 1.0, false, "a probability");
    check_option("--delay", o.faults.p_delay, 0.0, 1.0, false, "a probability");
    if (o.faults.p_drop + o.faults.p_corrupt + o.faults.p_delay > 1.0)
      throw std::invalid_argument("--drop + --corrupt + --delay add up to more than 1");
    check_option("--icount", o.icount_shift, -1, 10, false, "the shift");
    check_option("--period-timeout", o.period_timeout_ms, 0, 3600000, true, "the timeout", "ms");
    if (!nan_burst.empty()) {
      const auto v = quadfx::sim::split_colon_numbers(nan_burst, "--nan-burst", 2);
      check_option("--nan-burst " + nan_burst + ": T", v[0], 0.0, c.seconds, false, "the start", "s (within --seconds)");
      check_option("--nan-burst " + nan_burst + ": D", v[1], 0.0, 3600.0, true, "the duration", "s");
      o.faults.nan_burst_start_s = v[0];
      o.faults.nan_burst_duration_s = v[1];
    }
    // The image before QEMU starts: an ARM ELF built for this board.
    if (o.board != "host") {
      const std::string elf =
          o.firmware_elf.empty() ? quadfx::hil::default_firmware_path(o.board, o.controller) : o.firmware_elf;
      if (quadfx::hil::is_qemu_board(o.board) && std::filesystem::exists(elf))
        quadfx::hil::check_firmware_image(elf, o.board);
    }
    c.record = !out_dir.empty();
    if (replay) {
      if (out_dir.empty()) throw std::invalid_argument("--replay needs --out DIR");
      quadfx::sim::replay_stride(replay_fps, c.world.dt_s);  // throws a bad rate
      c.replay_fps = replay_fps;
    }
    o.shadow = !no_shadow;
    if (!out_dir.empty()) std::filesystem::create_directories(out_dir);

    const quadfx::hil::HilResult r = quadfx::hil::run_hil(o);
    const nlohmann::json summary = quadfx::hil::hil_json(o, r);
    if (!out_dir.empty()) {
      quadfx::sim::write_file_atomic(out_dir + "/timeseries.csv", quadfx::sim::timeseries_csv(r.run));
      quadfx::sim::write_file_atomic(out_dir + "/summary.json", summary.dump(2) + "\n");
      if (replay) {
        quadfx::sim::write_file_atomic(out_dir + "/" + quadfx::sim::kReplayFileName,
                                       quadfx::sim::encode_replay(c, r.run, summary));
      }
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
    if (require_recovery && (r.damping_periods + r.stance_periods == 0 || !r.recovered_after_failsafe)) {
      std::fprintf(stderr, "quadfx-hil: check failed: %s\n",
                   r.damping_periods + r.stance_periods == 0 ? "the board never entered stance or damping"
                                                             : "the board did not come back to run from its failsafe");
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
