#include "quadfx/app/control_loop.hpp"

namespace quadfx::app {

using link::SafetyMode;
using link::Stage;
using link::StatusCounter;

namespace {
constexpr std::size_t stage(Stage s) noexcept { return static_cast<std::size_t>(s); }
}  // namespace

ControlLoop::ControlLoop(fw::Controller& controller, const fw::RobotDescription& robot, TxFn tx,
                         void* tx_ctx, const LoopConfig& config) noexcept
    : controller_(&controller), supervisor_(robot, config.safety), tx_(tx), tx_ctx_(tx_ctx),
      config_(config) {
  reset();
}

void ControlLoop::reset() noexcept {
  controller_->reset();
  decoder_.reset();
  have_pending_ = false;
  have_used_ = false;
  last_used_tick_ = 0;
  mode_ = SafetyMode::Boot;
  missed_streak_ = 0;
  valid_streak_ = 0;
  outage_periods_ = 0;
  last_q_rad_ = supervisor_.robot().default_q_rad;
  last_policy_steps_ = controller_->telemetry().policy_steps;
  counters_ = link::StatusCounters{};
  out_ = link::ActuationFrame{};
  supervisor_.damping_actuation(last_q_rad_, out_.actuation);
  telemetry_ = link::TelemetryFrame{};
  rx_count_ = 0;
  tx_count_ = 0;
  tx_seq_ = 0;
  type_errors_own_ = 0;
  stop_requested_ = false;
}

void ControlLoop::receive(const std::uint8_t* data, std::size_t size) noexcept {
  std::uint32_t t0 = now();
  while (size > 0) {
    link::FrameDecoder::Result r;
    const std::size_t used = decoder_.feed(data, size, r);
    data += used;
    size -= used;
    if (r != link::FrameDecoder::Result::Frame) continue;
    const link::FrameView& f = decoder_.frame();
    if (f.type == link::FrameType::Sync) {
      link::SyncFrame sync;
      link::decode_body(f.body, f.body_size, sync);
      rx_count_ += elapsed(t0, now());
      if (sync.flags & link::kSyncFlagStop) {
        stop_requested_ = true;
        return;  // the rest of the input is after the end of the session
      }
      run_period(sync.tick, true);
      t0 = now();
    } else {
      on_frame(f);
    }
  }
  rx_count_ += elapsed(t0, now());
}

void ControlLoop::on_frame(const link::FrameView& f) noexcept {
  if (f.type != link::FrameType::Sensor) {
    ++type_errors_own_;  // a board-to-host frame sent to the board
    return;
  }
  link::SensorFrame s;
  link::decode_body(f.body, f.body_size, s);
  if (have_used_ && static_cast<std::int32_t>(s.tick - last_used_tick_) <= 0) {
    count(StatusCounter::LateSensorFrames);  // a period already run with a newer frame
    return;
  }
  if (have_pending_) count(StatusCounter::LateSensorFrames);  // superseded before use
  pending_ = s;
  pending_seq_ = f.seq;
  have_pending_ = true;
}

void ControlLoop::run_period(std::uint32_t tick, bool lockstep) noexcept {
  const std::uint32_t t_start = now();
  count(StatusCounter::Periods);
  link::StageCounts stages{};
  stages[stage(Stage::LinkRx)] = rx_count_;
  stages[stage(Stage::LinkTx)] = tx_count_;
  rx_count_ = 0;

  // ---- which input this period has
  bool fresh = false, late = false;
  if (have_pending_) {
    fresh = !lockstep || pending_.tick == tick;
    late = !fresh;
    if (late) count(StatusCounter::LateSensorFrames);
    have_pending_ = false;
  }
  bool valid = false, late_valid = false;
  if (fresh || late) {
    const SensorCheck check = supervisor_.check_sensors(pending_.sensors);
    if (check == SensorCheck::NotFinite) count(StatusCounter::SensorNanRejects);
    if (check == SensorCheck::OutOfRange) count(StatusCounter::SensorRangeRejects);
    valid = fresh && check == SensorCheck::Ok;
    late_valid = late && check == SensorCheck::Ok;
  }

  // ---- watchdog / mode
  const SafetyConfig& cfg = supervisor_.config();
  if (valid) {
    missed_streak_ = 0;
    ++valid_streak_;
    if (mode_ == SafetyMode::Boot || mode_ == SafetyMode::Damping) {
      if (valid_streak_ >= cfg.valid_periods_to_run) {
        if (mode_ == SafetyMode::Damping) count(StatusCounter::Recoveries);
        if (mode_ == SafetyMode::Boot || outage_periods_ >= cfg.reset_after_missed_periods)
          controller_->reset();
        mode_ = SafetyMode::Run;
      }
    } else {
      mode_ = SafetyMode::Run;
    }
    have_used_ = true;
    last_used_tick_ = pending_.tick;
    last_q_rad_ = pending_.sensors.q_rad;
    input_ = pending_;
    input_seq_ = pending_seq_;
  } else {
    count(StatusCounter::MissedPeriods);
    valid_streak_ = 0;
    ++missed_streak_;
    if (late_valid) {
      // A valid frame for an earlier period arrived during this one: the link is alive, its
      // data one period old. It restarts the watchdog (hold, not damping) and is what a hold
      // step runs on; it never ends damping (that needs a fresh frame).
      missed_streak_ = 1;
      input_ = pending_;
      input_seq_ = pending_seq_;
      last_used_tick_ = pending_.tick;
      last_q_rad_ = pending_.sensors.q_rad;
    }
    if (missed_streak_ == 1 && mode_ != SafetyMode::Damping) outage_periods_ = 0;
    ++outage_periods_;
    if (mode_ == SafetyMode::Run || mode_ == SafetyMode::Hold) {
      if (missed_streak_ >= cfg.missed_periods_to_damping) {
        mode_ = SafetyMode::Damping;
        count(StatusCounter::DampingEntries);
      } else {
        mode_ = SafetyMode::Hold;
      }
    }
  }

  out_.tick = tick;
  out_.mode = mode_;
  out_.flags = valid ? link::kActuationFlagFresh : 0;
  std::uint32_t t_safety = elapsed(t_start, now());

  // Run: the fresh frame. Hold: the last valid frame again (one period old), so the gait
  // clock keeps time through a single lost frame.
  if (mode_ == SafetyMode::Run || (mode_ == SafetyMode::Hold && cfg.step_on_hold)) {
    fw::Commands cmd = input_.commands;
    std::uint32_t t0 = now();
    const ClampCounts cc = supervisor_.clamp_commands(cmd, input_.gait_raw);
    if (valid) {
      count(StatusCounter::CommandClamps, cc.clamped);
      count(StatusCounter::CommandRejects, cc.replaced);
      if (input_.flags & link::kSensorFlagResetController) controller_->reset();
    }
    std::uint32_t t1 = now();
    controller_->step(input_.sensors, cmd, out_.actuation);
    std::uint32_t t2 = now();
    const ClampCounts ac = supervisor_.clamp_actuation(input_.sensors, out_.actuation);
    count(StatusCounter::TorqueClamps, ac.clamped);
    count(StatusCounter::PositionClamps, ac.position);
    count(StatusCounter::ControllerFaults, ac.replaced);
    std::uint32_t t3 = now();
    t_safety += elapsed(t0, t1) + elapsed(t2, t3);
    stages[stage(Stage::Controller)] = elapsed(t1, t2);
    count(StatusCounter::Steps);
    out_.sensor_seq = input_seq_;
    const std::uint32_t steps = controller_->telemetry().policy_steps;
    if (steps != last_policy_steps_) {
      out_.flags |= link::kActuationFlagPolicyTick;
      if (trace_fn_) trace_fn_(trace_ctx_, telemetry_.trace);
    }
    last_policy_steps_ = steps;
    if (stages_fn_) {
      std::uint32_t obs = 0, est = 0, pol = 0, pd = 0;
      if (stages_fn_(stages_ctx_, &obs, &est, &pol, &pd)) {
        stages[stage(Stage::Observation)] = obs;
        stages[stage(Stage::Estimator)] = est;
        stages[stage(Stage::Policy)] = pol;
        stages[stage(Stage::Pd)] = pd;
      }
    }
  } else if (mode_ == SafetyMode::Boot || mode_ == SafetyMode::Damping) {
    supervisor_.damping_actuation(last_q_rad_, out_.actuation);
  }
  // Hold without step_on_hold: out_.actuation keeps the previous period's command.
  stages[stage(Stage::Safety)] = t_safety;
  stages[stage(Stage::Total)] = elapsed(t_start, now());

  telemetry_.tick = tick;
  telemetry_.telemetry = controller_->telemetry();
  telemetry_.stages = stages;
  transmit();
}

void ControlLoop::sync_link_counters() noexcept {
  const link::DecoderCounters& d = decoder_.counters();
  counters_[static_cast<std::size_t>(StatusCounter::FramesOk)] = d.frames_ok;
  counters_[static_cast<std::size_t>(StatusCounter::CrcErrors)] = d.crc_errors;
  counters_[static_cast<std::size_t>(StatusCounter::FramingErrors)] = d.framing_errors;
  counters_[static_cast<std::size_t>(StatusCounter::VersionErrors)] = d.version_errors;
  counters_[static_cast<std::size_t>(StatusCounter::SeqGaps)] = d.seq_gaps;
  counters_[static_cast<std::size_t>(StatusCounter::SeqStale)] = d.seq_stale;
  // TypeErrors collects the decoder's and the loop's own (wrong direction) ones.
}

void ControlLoop::transmit() noexcept {
  const std::uint32_t t0 = now();
  const std::uint32_t own_type_errors = type_errors_own_;
  sync_link_counters();
  counters_[static_cast<std::size_t>(StatusCounter::TypeErrors)] =
      decoder_.counters().type_errors + own_type_errors;
  out_.counters = counters_;
  std::uint8_t wire[link::kMaxWireSize];
  std::size_t n = link::encode(out_, tx_seq_++, wire, sizeof wire);
  if (tx_ && n) tx_(tx_ctx_, wire, n);
  if (config_.send_telemetry) {
    n = link::encode(telemetry_, tx_seq_++, wire, sizeof wire);
    if (tx_ && n) tx_(tx_ctx_, wire, n);
  }
  tx_count_ = elapsed(t0, now());
}

}  // namespace quadfx::app
