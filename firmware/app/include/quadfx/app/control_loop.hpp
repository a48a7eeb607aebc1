// The control loop of the board, the same source on the host (tests, HIL reference) and on
// the Cortex-M boards (firmware/app/board/main.cpp):
//
//   bytes in -> FrameDecoder -> Sensor frame: kept as the period's input
//                            -> Sync frame:   run_period(tick)   (lock-step host-in-the-loop)
//   board timer -------------------------->   run_period(tick)   (free-running on a robot)
//   simulator (in process, no framing) ---->   run_period(sensors, commands, tick)
//
//   run_period:  watchdog + sensor checks -> command clamps -> controller.step (it decimates:
//                decision + execution layer every Rates::kDecimation-th period) -> actuation
//                clamps -> Actuation frame out (+ Telemetry frame)
//
// Modes (link::SafetyMode), the failsafe ladder: Boot until the first valid_periods_to_run
// valid frames (for ever when the boot self-test failed: refuse_run); Run; Hold for one period
// without a valid frame (the controller steps once more on the last valid frame, or with
// step_on_hold false the last output is repeated); Stance after missed_periods_to_damping
// such periods (a standing pose for the gait phase the outage began in, gains ramped, on the
// last valid state) up to stance_max_periods missed periods; Damping beyond, or at once when
// the last valid state shows the body falling; back to Run after valid_periods_to_run valid
// frames in a row, the output blended from the failsafe one over recovery_blend_periods (the
// controller is reset after a long outage). Every output goes through the supervisor's
// actuation limits. Every event is counted in link::StatusCounters, sent in every Actuation
// frame.
//
// In lock-step mode a Sensor frame counts for the period whose Sync carries the same tick; an
// older frame is late (counted, not used). Without heap, exceptions or blocking.
#pragma once

#include <cstddef>
#include <cstdint>

#include "quadfx/app/safety.hpp"
#include "quadfx/fw/types.hpp"
#include "quadfx/link/protocol.hpp"

namespace quadfx::app {

/// Sends bytes on the link (the board's UART, a host socket, a test buffer). Must not fail;
/// a full transmit path may drop bytes (the receiver counts what it lost).
using TxFn = void (*)(void* ctx, const std::uint8_t* data, std::size_t size);
/// A free-running counter for profiling (instructions or cycles, wrapping). Optional.
using CounterFn = std::uint32_t (*)();

/// Optional per-stage report of the controller (observation, estimator, policy, PD) for the
/// period just stepped, in the same counter units. Return false when not available.
using ControllerStagesFn = bool (*)(void* ctx, std::uint32_t* observation, std::uint32_t* estimator,
                                    std::uint32_t* policy, std::uint32_t* pd);

/// Optional: fills the network trace of the telemetry frame after a policy step.
using NetworkTraceFn = void (*)(void* ctx, link::NetworkTrace& trace);

struct LoopConfig {
  SafetyConfig safety{};
  bool send_telemetry = true;
};

class ControlLoop {
 public:
  ControlLoop(fw::Controller& controller, const fw::RobotDescription& robot, TxFn tx, void* tx_ctx,
              const LoopConfig& config = LoopConfig{}) noexcept;

  /// `mask`: the counter's width (differences are taken modulo mask + 1).
  void set_counter(CounterFn fn, std::uint32_t mask = 0xFFFFFFFFu) noexcept {
    counter_ = fn;
    counter_mask_ = mask;
  }
  void set_controller_stages(ControllerStagesFn fn, void* ctx) noexcept {
    stages_fn_ = fn;
    stages_ctx_ = ctx;
  }

  void set_network_trace(NetworkTraceFn fn, void* ctx) noexcept {
    trace_fn_ = fn;
    trace_ctx_ = ctx;
  }

  /// Back to Boot: counters, decoder, controller and sequence numbers reset.
  void reset() noexcept;

  /// Feeds received bytes; runs a period for each Sync frame in them.
  void receive(const std::uint8_t* data, std::size_t size) noexcept;

  /// One control period now. `lockstep`: only a sensor frame with this tick counts.
  void run_period(std::uint32_t tick, bool lockstep) noexcept;

  /// The in-process bridge (the simulator, no framing): one control period on these sensors
  /// and commands, as if a Sensor frame with them and a Sync frame with `tick` had arrived.
  /// The same stages as the framed path (sensor checks, watchdog and modes, command clamps,
  /// controller, actuation clamps, counters, telemetry); `tick` must increase from call to
  /// call. Returns the period's actuation (last_output().actuation). With no TxFn nothing is
  /// encoded.
  const fw::Actuation& run_period(const fw::Sensors& sensors, const fw::Commands& commands,
                                  std::uint32_t tick) noexcept;

  link::SafetyMode mode() const noexcept { return mode_; }
  const link::StatusCounters& counters() const noexcept { return counters_; }
  std::uint32_t counter(link::StatusCounter c) const noexcept {
    return counters_[static_cast<std::size_t>(c)];
  }
  const link::ActuationFrame& last_output() const noexcept { return out_; }
  /// The state the last output was limited on: in Run and Hold the frame the controller
  /// stepped on; in Stance and Damping without a valid frame for the period, the last valid
  /// joint positions at rest (qd = 0: what the failsafe command brings the joints to); before
  /// any valid frame, the default frame at rest. Supervisor::check_actuation(limited_state(),
  /// last_output().actuation) holds after every period.
  const fw::Sensors& limited_state() const noexcept { return limited_; }
  const link::TelemetryFrame& last_telemetry() const noexcept { return telemetry_; }
  const Supervisor& supervisor() const noexcept { return supervisor_; }
  /// A Sync frame with kSyncFlagStop arrived (the host ended the session).
  bool stop_requested() const noexcept { return stop_requested_; }

  /// The boot self-test's result: with a non-zero count of failures the loop never leaves
  /// Boot (damping output), whatever the frames say; the count is reported in the
  /// SelfTestFailures counter (kept across reset()). 0: Run allowed.
  void refuse_run(std::uint32_t self_test_failures) noexcept;
  bool run_refused() const noexcept { return run_refused_; }

 private:
  void on_frame(const link::FrameView& frame) noexcept;
  void count(link::StatusCounter c, std::uint32_t n = 1) noexcept {
    counters_[static_cast<std::size_t>(c)] += n;
  }
  std::uint32_t now() const noexcept { return counter_ ? counter_() : 0u; }
  std::uint32_t elapsed(std::uint32_t t0, std::uint32_t t1) const noexcept {
    return (t1 - t0) & counter_mask_;
  }
  void sync_link_counters() noexcept;
  void transmit() noexcept;
  bool falling(const fw::Sensors& s) const noexcept;
  void set_limited_state(bool measured) noexcept;
  void enter_stance() noexcept;
  void stance_actuation(fw::Actuation& a) const noexcept;
  void blend_from_fallback() noexcept;

  fw::Controller* controller_;
  Supervisor supervisor_;
  TxFn tx_;
  void* tx_ctx_;
  LoopConfig config_;
  CounterFn counter_ = nullptr;
  std::uint32_t counter_mask_ = 0xFFFFFFFFu;
  ControllerStagesFn stages_fn_ = nullptr;
  void* stages_ctx_ = nullptr;
  NetworkTraceFn trace_fn_ = nullptr;
  void* trace_ctx_ = nullptr;

  link::FrameDecoder decoder_{};
  link::SensorFrame pending_{};
  link::SensorFrame input_{};  // the last valid frame (used again in Hold)
  fw::Sensors limited_{};      // the state the last output was limited on (limited_state())
  std::uint16_t input_seq_ = 0;
  std::uint16_t pending_seq_ = 0;
  bool have_pending_ = false;
  bool have_used_ = false;
  std::uint32_t last_used_tick_ = 0;

  link::SafetyMode mode_ = link::SafetyMode::Boot;
  int missed_streak_ = 0;
  int valid_streak_ = 0;
  int outage_periods_ = 0;  // missed periods of the current (or last) outage
  fw::JointVec last_q_rad_{};
  std::uint32_t last_policy_steps_ = 0;
  float cos_fall_tilt_ = 0.0f;
  // failsafe ladder
  fw::Actuation stance_from_{};  // the command at stance entry
  fw::LegVec stance_contact_{};  // the desired contact at stance entry
  int stance_periods_ = 0;
  fw::Actuation fallback_{};     // the last failsafe output, blended out on recovery
  int recovery_left_ = 0;
  int recovery_total_ = 0;
  bool run_refused_ = false;
  std::uint32_t self_test_failures_ = 0;

  link::StatusCounters counters_{};
  link::ActuationFrame out_{};
  link::TelemetryFrame telemetry_{};
  std::uint32_t rx_count_ = 0;  // counter units spent decoding since the last period
  std::uint32_t tx_count_ = 0;  // counter units of the previous period's transmit
  std::uint16_t tx_seq_ = 0;
  std::uint32_t type_errors_own_ = 0;
  bool stop_requested_ = false;
};

}  // namespace quadfx::app
