// Host-in-the-loop: the Bullet world stepped in lock-step with a board over the serial link.
//
// Every control period k (tick k + 1):
//   host:  sensors = world.sensors()   [NaN burst: every sensor value NaN inside the window]
//          Sensor frame (tick, sensors, commands)  -> fault injector -> board
//          Sync frame (tick)                       -> board (never faulted: it stands for the
//                                                     board's timer interrupt)
//   board: one control period (firmware/app): Actuation + Telemetry frames back
//   host:  world.apply(actuation); world.step(); metrics as in `quadfx-sim run`
//
// Fault injector (its own seeded RNG, so a run is reproducible): per sensor frame, drop it
// (p_drop), else flip 1..3 random bits anywhere in its wire bytes (p_corrupt), else deliver it
// after its period's Sync (p_delay: the board must not use it for that period).
//
// Shadow: the same bytes go to the host build of the same loop and controller (HostBoard);
// its frames are compared with the board's field by field: the fixed-point network output is
// expected bit-identical whenever the network inputs are (their CRC-32s match).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "quadfx/link/protocol.hpp"
#include "quadfx/sim/run.hpp"

namespace quadfx::hil {

struct FaultConfig {
  double p_drop = 0.0;
  double p_corrupt = 0.0;
  double p_delay = 0.0;
  double nan_burst_start_s = -1.0;  // < 0: no burst
  double nan_burst_duration_s = 0.0;
  std::uint64_t seed = 1;
};

struct HilOptions {
  sim::RunConfig run{};  // world, reset, commands, seconds, metrics, stop_on_fall
  std::string board = "mps2-an386";  // mps2-an386, mps2-an500, netduinoplus2, host
  std::string controller = "adaptive";  // adaptive (quadfx-fw) or reference (quadfx-fw-reference)
  std::string firmware_elf;          // empty: default_firmware_path(board)
  std::string qemu = "qemu-system-arm";
  int icount_shift = 0;
  std::string board_log_path;  // keep the board's semihosting log here
  FaultConfig faults{};
  bool shadow = true;          // compare with the host build of the loop
  int period_timeout_ms = 10000;
};

struct FaultCounts {
  std::uint64_t sensor_frames = 0;
  std::uint64_t dropped = 0;
  std::uint64_t corrupted = 0;
  std::uint64_t delayed = 0;
  std::uint64_t nan_frames = 0;
  std::uint64_t corrupted_accepted = 0;  // the board used a corrupted frame (must stay 0)
};

/// Board vs host-loop comparison over the whole run.
struct ShadowReport {
  bool enabled = false;
  std::uint64_t periods = 0;
  std::uint64_t actuation_mismatch_periods = 0;  // any actuation float differs in bits
  std::array<double, 5> max_abs_diff{};          // q_des, qd_des, kp, kd, tau_ff
  std::uint64_t status_mismatch_periods = 0;     // mode, flags, sensor_seq or counters differ
                                                 // (clamp counters apart: below)
  std::uint64_t torque_clamps_board = 0, torque_clamps_host = 0;
  std::uint64_t policy_steps = 0;
  std::uint64_t observation_crc_mismatches = 0;  // network inputs differ (float code upstream)
  std::uint64_t estimator_input_crc_mismatches = 0;
  std::uint64_t action_mismatch_same_input = 0;  // network output differs given the same input
  std::uint64_t action_mismatch_any = 0;
  double max_action_abs_diff = 0.0;
};

struct StageStats {
  // Per stage: mean and max over periods, in board counter ticks; split by policy ticks.
  std::array<double, link::kNumStages> mean_policy{}, max_policy{}, mean_other{}, max_other{};
  std::uint64_t policy_periods = 0, other_periods = 0;
};

struct HilResult {
  sim::RunResult run{};
  link::StatusCounters board_counters{};
  FaultCounts faults{};
  ShadowReport shadow{};
  StageStats stages{};
  std::uint64_t periods = 0;
  std::uint64_t damping_periods = 0;
  std::uint64_t hold_periods = 0;
  double last_damping_s = -1.0;  // time of the last period in damping
  bool recovered_after_damping = false;  // Run again after the last damping period
  std::uint64_t stance_periods = 0;
  bool recovered_after_failsafe = false;  // Run again after the last stance or damping period
  /// The PD torque of each actuation (quadfx/fw/pd.hpp) at the world's true joint state at the
  /// start of its period: the largest ratio to the joint's limit, and the joint-periods above
  /// the limit (the motor saturates there). During a sensor outage the board limits on its
  /// last valid state, so these show what the failsafe output asks of the real joints.
  double max_torque_bound_ratio = 0.0;
  std::uint64_t over_limit_joint_periods = 0;
  int board_exit_status = -1;
  long stack_high_water_bytes = -1;  // parsed from the board log
  std::string board_name;
  std::string board_log;
  double wall_s = 0.0;
};

/// Runs one HIL episode. Throws std::invalid_argument (bad options) or std::runtime_error
/// (QEMU / link failure), naming the problem.
HilResult run_hil(const HilOptions& options);

/// build/cortex-m4/bin/quadfx-fw.elf for mps2-an386, build/cortex-m7/... for mps2-an500,
/// build/cortex-m4-stm32/... for netduinoplus2
/// (quadfx-fw-reference.elf for the reference controller), found from the executable's folder
/// upwards (the cross build beside this one); the nearest guess when none exists.
std::string default_firmware_path(const std::string& board, const std::string& controller);
/// True for the QEMU machines quadfx-hil runs firmware on (mps2-an386, mps2-an500, netduinoplus2).
bool is_qemu_board(const std::string& board) noexcept;
/// A QEMU board's counter ticks to instructions under -icount shift N (one instruction = 2^N
/// ns); 0 for a board that is not a QEMU machine.
double ticks_to_instructions(const std::string& board, int icount_shift) noexcept;

nlohmann::json hil_json(const HilOptions& options, const HilResult& result);
std::string format_hil_report(const HilOptions& options, const HilResult& result);

}  // namespace quadfx::hil
