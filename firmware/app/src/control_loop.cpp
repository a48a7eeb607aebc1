#include "quadfx/app/control_loop.hpp"

namespace quadfx::app {

using link::Stage;
using link::StatusCounter;

namespace {
constexpr std::size_t stage(Stage s) noexcept { return static_cast<std::size_t>(s); }
}  // namespace

ControlLoop::ControlLoop(fw::Controller& controller, const fw::RobotDescription& robot, TxFn tx,
                         void* tx_ctx, const LoopConfig& config) noexcept
    : controller_(&controller), supervisor_(robot, config.safety), ladder_(config.safety), tx_(tx),
      tx_ctx_(tx_ctx), config_(config) {
  reset();
}

void ControlLoop::reset() noexcept {
  controller_->reset();
  intake_.reset();
  ladder_.reset();
  last_q_rad_ = supervisor_.robot().default_q_rad;
  last_policy_steps_ = controller_->telemetry().policy_steps;
  counters_ = link::StatusCounters{};
  counters_[static_cast<std::size_t>(StatusCounter::SelfTestFailures)] = self_test_failures_;
  late_in_period_ = 0;
  stance_periods_ = 0;
  recovery_left_ = 0;
  out_ = link::ActuationFrame{};
  supervisor_.damping_actuation(last_q_rad_, out_.actuation);
  set_limited_state(true);
  telemetry_ = link::TelemetryFrame{};
  rx_count_ = 0;
  tx_count_ = 0;
  tx_seq_ = 0;
  stop_requested_ = false;
}

void ControlLoop::receive(const std::uint8_t* data, std::size_t size) noexcept {
  std::uint32_t t0 = now();
  link::SyncFrame sync;
  while (intake_.feed(data, size, sync) == FrameIntake::Fed::Sync) {
    rx_count_.fetch_add(elapsed(t0, now()), std::memory_order_relaxed);
    if (sync.flags & link::kSyncFlagStop) {
      stop_requested_.store(true, std::memory_order_release);
      return;  // the rest of the input is after the end of the session
    }
    run_period(sync.tick, true);
    t0 = now();
  }
  rx_count_.fetch_add(elapsed(t0, now()), std::memory_order_relaxed);
}

void ControlLoop::receive_async(const std::uint8_t* data, std::size_t size) noexcept {
  const std::uint32_t t0 = now();
  link::SyncFrame sync;
  while (intake_.feed(data, size, sync) == FrameIntake::Fed::Sync) {
    if (sync.flags & link::kSyncFlagStop) stop_requested_.store(true, std::memory_order_release);
  }
  rx_count_.fetch_add(elapsed(t0, now()), std::memory_order_relaxed);
}

void ControlLoop::run_period(std::uint32_t tick, bool lockstep) noexcept {
  const std::uint32_t t_start = now();
  count(StatusCounter::Periods);
  link::StageCounts stages{};
  stages[stage(Stage::LinkRx)] = rx_count_.exchange(0, std::memory_order_relaxed);
  stages[stage(Stage::LinkTx)] = tx_count_;

  // ---- frame intake: the newest frame handed over since the last period
  const PendingFrame* pending = intake_.take();
  bool fresh = false, late = false;
  if (pending) {
    fresh = !lockstep || pending->frame.tick == tick;
    late = !fresh;
    if (late) ++late_in_period_;
  }
  bool valid = false, late_valid = false;
  if (pending) {
    const SensorCheck check = supervisor_.check_sensors(pending->frame.sensors);
    if (check == SensorCheck::NotFinite) count(StatusCounter::SensorNanRejects);
    if (check == SensorCheck::OutOfRange) count(StatusCounter::SensorRangeRejects);
    valid = fresh && check == SensorCheck::Ok;
    late_valid = late && check == SensorCheck::Ok;
  }
  // A valid frame (fresh, or for an earlier period: the link is alive, its data one period
  // old) is the last valid state: what Hold steps on and what the ladder checks for a fall.
  if (valid || late_valid) {
    input_ = pending->frame;
    input_seq_ = pending->seq;
    last_q_rad_ = input_.sensors.q_rad;
    intake_.mark_used(input_.tick);
  }

  // ---- failsafe ladder: Run -> Hold -> Stance -> Damping (failsafe_ladder.hpp)
  const SafetyConfig& cfg = supervisor_.config();
  const LadderStep rung = ladder_.step(valid, late_valid, input_.sensors);
  const SafetyMode mode = rung.mode;
  if (rung.back_to_run) {
    if (rung.reset_controller) controller_->reset();
    recovery_total_ = rung.blend_periods;
    recovery_left_ = rung.blend_periods;
    fallback_ = out_.actuation;
  }
  if (rung.entered_stance) enter_stance();

  out_.tick = tick;
  out_.mode = mode;
  out_.flags = valid ? link::kActuationFlagFresh : 0;
  std::uint32_t t_safety = elapsed(t_start, now());

  // Run: the fresh frame. Hold: the last valid frame again (one period old), so the gait
  // clock keeps time through a single lost frame.
  if (mode == SafetyMode::Run || (mode == SafetyMode::Hold && cfg.step_on_hold)) {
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
    if (recovery_left_ > 0 && mode == SafetyMode::Run) {
      blend_from_fallback();
      --recovery_left_;
    }
    set_limited_state(true);  // the frame the controller stepped on
    const ClampCounts ac = supervisor_.clamp_actuation(limited_, out_.actuation);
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
  } else if (mode == SafetyMode::Stance) {
    ++stance_periods_;
    stance_actuation(out_.actuation);
    set_limited_state(valid);
    const ClampCounts ac = supervisor_.clamp_actuation(limited_, out_.actuation);
    count(StatusCounter::TorqueClamps, ac.clamped);
  } else if (mode == SafetyMode::Boot || mode == SafetyMode::Damping) {
    supervisor_.damping_actuation(last_q_rad_, out_.actuation);
    // Without a valid frame: the joints at rest (Boot before any frame: the default frame).
    set_limited_state(valid);
    const ClampCounts ac = supervisor_.clamp_actuation(limited_, out_.actuation);
    count(StatusCounter::TorqueClamps, ac.clamped);
  }
  // Hold without step_on_hold: out_.actuation keeps the previous period's command.
  stages[stage(Stage::Safety)] = t_safety;
  stages[stage(Stage::Total)] = elapsed(t_start, now());

  telemetry_.tick = tick;
  telemetry_.telemetry = controller_->telemetry();
  telemetry_.stages = stages;
  transmit();
}

const fw::Actuation& ControlLoop::run_period(const fw::Sensors& sensors, const fw::Commands& commands,
                                             std::uint32_t tick) noexcept {
  // What the intake would keep of a Sensor frame carrying these values for this tick.
  link::SensorFrame frame;
  frame.tick = tick;
  frame.flags = 0;
  frame.sensors = sensors;
  frame.commands = commands;
  frame.gait_raw = static_cast<std::uint8_t>(commands.gait);
  intake_.offer(frame);
  run_period(tick, true);
  return out_.actuation;
}

void ControlLoop::set_limited_state(bool measured) noexcept {
  // `measured`: the last valid frame as it is (Run, Hold, a failsafe period with a valid frame).
  // Otherwise there is no valid frame for this period: the joint positions are the last valid
  // ones and the velocities those the failsafe command brings the joints to, rest (qd_des
  // ramps to 0).
  // The last valid velocities are up to stance_max_periods old; limiting on them made the
  // clamp move qd_des towards them (its first remedy, safety.cpp), so a stance commanded a
  // swing leg's stale speed for the rest of the outage (firmware/app/README.md, "Failsafe
  // ladder").
  limited_ = input_.sensors;
  if (measured) return;
  for (float& qd : limited_.qd_rad_s) qd = 0.0f;
}

void ControlLoop::enter_stance() noexcept {
  stance_from_ = out_.actuation;  // the last command (Run or Hold), already within the limits
  stance_contact_ = controller_->telemetry().desired_contact;
  stance_periods_ = 0;
}

void ControlLoop::stance_actuation(fw::Actuation& a) const noexcept {
  const SafetyConfig& cfg = supervisor_.config();
  const float t = static_cast<float>(stance_periods_) * cfg.period_s;
  const float g = cfg.stance_ramp_s > 0.0f && t < cfg.stance_ramp_s ? t / cfg.stance_ramp_s : 1.0f;
  const float p_swing = cfg.stance_blend_s > 0.0f && t < cfg.stance_blend_s ? t / cfg.stance_blend_s : 1.0f;
  const float p_support =
      cfg.stance_support_blend_s > 0.0f && t < cfg.stance_support_blend_s ? t / cfg.stance_support_blend_s : 1.0f;
  const fw::JointVec& pose = supervisor_.robot().default_q_rad;
  for (unsigned u = 0; u < static_cast<unsigned>(fw::kNumJoints); ++u) {
    const fw::Actuation& f = stance_from_;
    // From the posture of the gait phase the outage began in: a leg in swing is brought down
    // to the standing pose first, a leg in stance follows slowly (it carries the body).
    const bool support = stance_contact_[u / fw::kJointsPerLeg] >= cfg.stance_contact_threshold;
    const float p = support ? p_support : p_swing;
    a.q_des_rad[u] = f.q_des_rad[u] + p * (pose[u] - f.q_des_rad[u]);
    a.kp_nm_rad[u] = f.kp_nm_rad[u] + g * (cfg.stance_kp_nm_rad - f.kp_nm_rad[u]);
    a.kd_nm_s_rad[u] = f.kd_nm_s_rad[u] + g * (cfg.stance_kd_nm_s_rad - f.kd_nm_s_rad[u]);
    a.qd_des_rad_s[u] = (1.0f - g) * f.qd_des_rad_s[u];
    a.tau_ff_nm[u] = (1.0f - g) * f.tau_ff_nm[u];
  }
}

void ControlLoop::blend_from_fallback() noexcept {
  // recovery_left_ = N .. 1 (N = recovery_total_): the controller's share 1/(N+1) .. N/(N+1).
  const float w = 1.0f - static_cast<float>(recovery_left_) / static_cast<float>(recovery_total_ + 1);
  auto mix = [w](fw::JointVec& to, const fw::JointVec& from) noexcept {
    for (unsigned u = 0; u < static_cast<unsigned>(fw::kNumJoints); ++u) to[u] = from[u] + w * (to[u] - from[u]);
  };
  fw::Actuation& a = out_.actuation;
  mix(a.q_des_rad, fallback_.q_des_rad);
  mix(a.qd_des_rad_s, fallback_.qd_des_rad_s);
  mix(a.kp_nm_rad, fallback_.kp_nm_rad);
  mix(a.kd_nm_s_rad, fallback_.kd_nm_s_rad);
  mix(a.tau_ff_nm, fallback_.tau_ff_nm);
}

void ControlLoop::refuse_run(std::uint32_t self_test_failures) noexcept {
  const bool refused = self_test_failures != 0;
  ladder_.refuse_run(refused);
  self_test_failures_ = self_test_failures;
  counters_[static_cast<std::size_t>(StatusCounter::SelfTestFailures)] = self_test_failures;
  if (refused) supervisor_.damping_actuation(last_q_rad_, out_.actuation);
}

void ControlLoop::sync_counters() const noexcept {
  auto set = [this](StatusCounter c, std::uint32_t v) noexcept { counters_[static_cast<std::size_t>(c)] = v; };
  const link::DecoderCounters& d = intake_.decoder().counters();
  set(StatusCounter::FramesOk, d.frames_ok);
  set(StatusCounter::CrcErrors, d.crc_errors);
  set(StatusCounter::FramingErrors, d.framing_errors);
  set(StatusCounter::VersionErrors, d.version_errors);
  set(StatusCounter::SeqGaps, d.seq_gaps);
  set(StatusCounter::SeqStale, d.seq_stale);
  // The decoder's (unknown type, wrong length) and the intake's (a type the board never receives).
  set(StatusCounter::TypeErrors, d.type_errors + intake_.type_errors());
  set(StatusCounter::LateSensorFrames, late_in_period_ + intake_.late_frames());
  const LadderCounts& l = ladder_.counts();
  set(StatusCounter::MissedPeriods, l.missed_periods);
  set(StatusCounter::HoldPeriods, l.hold_periods);
  set(StatusCounter::StanceEntries, l.stance_entries);
  set(StatusCounter::StancePeriods, l.stance_periods);
  set(StatusCounter::StanceRecoveries, l.stance_recoveries);
  set(StatusCounter::DampingEntries, l.damping_entries);
  set(StatusCounter::DampingPeriods, l.damping_periods);
  set(StatusCounter::FallDampingEntries, l.fall_damping_entries);
  set(StatusCounter::Recoveries, l.recoveries);
}

void ControlLoop::transmit() noexcept {
  const std::uint32_t t0 = now();
  sync_counters();
  out_.counters = counters_;
  if (tx_ == nullptr) {  // in-process bridge: nobody to send frames to
    tx_count_ = elapsed(t0, now());
    return;
  }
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
