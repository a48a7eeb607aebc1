// The control loop of the board, the same source on the host (tests, HIL reference) and on
// the Cortex-M boards (firmware/app/board/main.cpp, firmware/boards/stm32f405/main.cpp):
//
//   bytes in -> FrameIntake (frame_intake.hpp): decode, refuse late frames, hand the newest
//               Sensor frame over to the next period (lock free)
//            -> Sync frame: run_period(tick, true)   (lock-step host-in-the-loop: receive())
//   board timer ------------> run_period(tick, false)  (free-running: FreeRunningClock)
//   simulator (in process, no framing) ------> run_period(sensors, commands, tick)
//
//   run_period (the orchestrator): the period's frame from the intake -> sensor checks
//     (Supervisor) -> FailsafeLadder::step (failsafe_ladder.hpp: Run, Hold, Stance, Damping,
//     Boot) -> by rung: command clamps + controller.step (it decimates: decision + execution
//     layer every Rates::kDecimation-th period), the stance output, or damping -> actuation
//     clamps -> Actuation frame out (+ Telemetry frame)
//
// Every output goes through the supervisor's actuation limits. Every event is counted in
// link::StatusCounters, sent in every Actuation frame. In lock-step mode a Sensor frame counts
// for the period whose Sync carries the same tick; an older frame is late (counted, not used).
// Without heap, exceptions or blocking.
//
// Contexts (which call may run where; firmware/app/README.md, "Contexts"):
//   producer (UART receive interrupt, or the thread reading the UART): receive_async()
//   period   (timer interrupt, a low-priority interrupt, or the thread): run_period(tick, false)
//   thread, with both quiet: the constructor, reset(), refuse_run(), set_*(), receive() (it
//            runs periods itself: lock-step only), run_period(sensors, commands, tick), and
//            the accessors (counters(), mode(), last_output(), ...)
// The producer and the period may preempt each other anywhere: the frame hand-over is lock
// free (FrameIntake), the producer's counters are single words. TxFn is called in the period's
// context: on a board with a free-running period it must not block (TxRing, tx_ring.hpp: the
// thread sends what the period queued). The CounterFn must be callable from both contexts.
#pragma once

#include <cstddef>
#include <cstdint>

#include "quadfx/app/failsafe_ladder.hpp"
#include "quadfx/app/frame_intake.hpp"
#include "quadfx/app/safety.hpp"
#include "quadfx/app/safety_mode.hpp"
#include "quadfx/app/shared_word.hpp"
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

  /// Lock-step: feeds received bytes; runs a period for each Sync frame in them (thread).
  void receive(const std::uint8_t* data, std::size_t size) noexcept;

  /// Free-running, producer context (the UART receive interrupt): feeds received bytes; the
  /// newest Sensor frame is kept for the next run_period(tick, false). Sync frames run no
  /// period; one with kSyncFlagStop sets stop_requested().
  void receive_async(const std::uint8_t* data, std::size_t size) noexcept;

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

  SafetyMode mode() const noexcept { return ladder_.mode(); }
  /// Every counter as of now (thread context).
  const link::StatusCounters& counters() const noexcept {
    sync_counters();
    return counters_;
  }
  std::uint32_t counter(link::StatusCounter c) const noexcept {
    return counters()[static_cast<std::size_t>(c)];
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
  const FailsafeLadder& ladder() const noexcept { return ladder_; }
  /// A Sync frame with kSyncFlagStop arrived (the host ended the session).
  bool stop_requested() const noexcept { return stop_requested_.load(std::memory_order_acquire); }

  /// The boot self-test's result: with a non-zero count of failures the loop never leaves
  /// Boot (damping output), whatever the frames say; the count is reported in the
  /// SelfTestFailures counter (kept across reset()). 0: Run allowed.
  void refuse_run(std::uint32_t self_test_failures) noexcept;
  bool run_refused() const noexcept { return ladder_.run_refused(); }

 private:
  void count(link::StatusCounter c, std::uint32_t n = 1) noexcept {
    counters_[static_cast<std::size_t>(c)] += n;
  }
  std::uint32_t now() const noexcept { return counter_ ? counter_() : 0u; }
  std::uint32_t elapsed(std::uint32_t t0, std::uint32_t t1) const noexcept {
    return (t1 - t0) & counter_mask_;
  }
  /// The counters kept by the intake, the decoder and the ladder, into counters_.
  void sync_counters() const noexcept;
  void transmit() noexcept;
  void set_limited_state(bool measured) noexcept;
  void enter_stance() noexcept;
  void stance_actuation(fw::Actuation& a) const noexcept;
  void blend_from_fallback() noexcept;

  fw::Controller* controller_;
  Supervisor supervisor_;
  FailsafeLadder ladder_;
  FrameIntake intake_{};
  TxFn tx_;
  void* tx_ctx_;
  LoopConfig config_;
  CounterFn counter_ = nullptr;
  std::uint32_t counter_mask_ = 0xFFFFFFFFu;
  ControllerStagesFn stages_fn_ = nullptr;
  void* stages_ctx_ = nullptr;
  NetworkTraceFn trace_fn_ = nullptr;
  void* trace_ctx_ = nullptr;

  link::SensorFrame input_{};  // the last valid frame (used again in Hold)
  fw::Sensors limited_{};      // the state the last output was limited on (limited_state())
  std::uint16_t input_seq_ = 0;

  fw::JointVec last_q_rad_{};
  std::uint32_t last_policy_steps_ = 0;
  // failsafe outputs
  fw::Actuation stance_from_{};  // the command at stance entry
  fw::LegVec stance_contact_{};  // the desired contact at stance entry
  int stance_periods_ = 0;
  fw::Actuation fallback_{};     // the last failsafe output, blended out on recovery
  int recovery_left_ = 0;
  int recovery_total_ = 0;
  std::uint32_t self_test_failures_ = 0;

  mutable link::StatusCounters counters_{};  // the period's own; the rest by sync_counters()
  std::uint32_t late_in_period_ = 0;         // LateSensorFrames counted by the period
  link::ActuationFrame out_{};
  link::TelemetryFrame telemetry_{};
  SharedWord<std::uint32_t> rx_count_{0};  // counter units spent decoding since the last period
  std::uint32_t tx_count_ = 0;  // counter units of the previous period's transmit
  std::uint16_t tx_seq_ = 0;
  SharedWord<bool> stop_requested_{false};
};

}  // namespace quadfx::app
