#include "quadfx/app/control_loop.hpp"

#include <cmath>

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
      config_(config), cos_fall_tilt_(std::cos(config.safety.fall_tilt_rad)) {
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
  counters_[static_cast<std::size_t>(StatusCounter::SelfTestFailures)] = self_test_failures_;
  stance_periods_ = 0;
  recovery_left_ = 0;
  out_ = link::ActuationFrame{};
  supervisor_.damping_actuation(last_q_rad_, out_.actuation);
  set_limited_state(true);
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

  // ---- watchdog / failsafe ladder: Run -> Hold -> Stance -> Damping (README)
  const SafetyConfig& cfg = supervisor_.config();
  if (valid) {
    missed_streak_ = 0;
    ++valid_streak_;
    if (mode_ == SafetyMode::Boot || mode_ == SafetyMode::Damping || mode_ == SafetyMode::Stance) {
      if (valid_streak_ >= cfg.valid_periods_to_run && !(mode_ == SafetyMode::Boot && run_refused_)) {
        if (mode_ == SafetyMode::Damping) count(StatusCounter::Recoveries);
        if (mode_ == SafetyMode::Stance) count(StatusCounter::StanceRecoveries);
        if (mode_ == SafetyMode::Boot || outage_periods_ >= cfg.reset_after_missed_periods)
          controller_->reset();
        // From a failsafe output back to the controller's: blended over as many periods as
        // the outage lasted, at most recovery_blend_periods (a two-period stance barely moved
        // away from the controller's command; frequent short outages must not keep the
        // output tied to a stale one).
        recovery_total_ = outage_periods_ < cfg.recovery_blend_periods ? outage_periods_ : cfg.recovery_blend_periods;
        recovery_left_ = mode_ == SafetyMode::Boot ? 0 : recovery_total_;
        fallback_ = out_.actuation;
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
      // data one period old. It restarts the watchdog (hold, not a further rung) and is what a
      // hold step runs on; it never ends stance or damping (that needs a fresh frame).
      missed_streak_ = 1;
      input_ = pending_;
      input_seq_ = pending_seq_;
      last_used_tick_ = pending_.tick;
      last_q_rad_ = pending_.sensors.q_rad;
    }
    if (missed_streak_ == 1 && mode_ != SafetyMode::Damping && mode_ != SafetyMode::Stance) outage_periods_ = 0;
    ++outage_periods_;
    const bool stance_ok = outage_periods_ <= cfg.stance_max_periods;
    if (mode_ == SafetyMode::Run || mode_ == SafetyMode::Hold) {
      if (missed_streak_ >= cfg.missed_periods_to_damping) {
        const bool fall = falling(input_.sensors);
        if (stance_ok && !fall) {
          enter_stance();
        } else {
          mode_ = SafetyMode::Damping;
          count(StatusCounter::DampingEntries);
          if (fall && cfg.stance_max_periods > 0) count(StatusCounter::FallDampingEntries);
        }
      } else {
        mode_ = SafetyMode::Hold;
      }
    } else if (mode_ == SafetyMode::Stance) {
      const bool fall = falling(input_.sensors);
      if (!stance_ok || fall) {
        mode_ = SafetyMode::Damping;
        count(StatusCounter::DampingEntries);
        if (fall) count(StatusCounter::FallDampingEntries);
      }
    }
  }
  if (mode_ == SafetyMode::Hold) count(StatusCounter::HoldPeriods);
  if (mode_ == SafetyMode::Stance) count(StatusCounter::StancePeriods);
  if (mode_ == SafetyMode::Damping) count(StatusCounter::DampingPeriods);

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
    if (recovery_left_ > 0 && mode_ == SafetyMode::Run) {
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
  } else if (mode_ == SafetyMode::Stance) {
    ++stance_periods_;
    stance_actuation(out_.actuation);
    set_limited_state(valid);
    const ClampCounts ac = supervisor_.clamp_actuation(limited_, out_.actuation);
    count(StatusCounter::TorqueClamps, ac.clamped);
  } else if (mode_ == SafetyMode::Boot || mode_ == SafetyMode::Damping) {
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
  // What on_frame() would keep of a Sensor frame carrying these values for this tick.
  if (have_pending_) count(StatusCounter::LateSensorFrames);  // never run: superseded
  pending_.tick = tick;
  pending_.flags = 0;
  pending_.sensors = sensors;
  pending_.commands = commands;
  pending_.gait_raw = static_cast<std::uint8_t>(commands.gait);
  pending_seq_ = static_cast<std::uint16_t>(pending_seq_ + 1u);
  have_pending_ = true;
  run_period(tick, true);
  return out_.actuation;
}

bool ControlLoop::falling(const fw::Sensors& s) const noexcept {
  // Projected gravity is a unit vector (checked): -g_z is the cosine of the tilt.
  const SafetyConfig& cfg = supervisor_.config();
  return !(-s.projected_gravity[2] >= cos_fall_tilt_) || std::fabs(s.omega_body_rad_s[0]) > cfg.fall_rate_rad_s ||
         std::fabs(s.omega_body_rad_s[1]) > cfg.fall_rate_rad_s;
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
  mode_ = SafetyMode::Stance;
  count(StatusCounter::StanceEntries);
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
  run_refused_ = self_test_failures != 0;
  self_test_failures_ = self_test_failures;
  counters_[static_cast<std::size_t>(StatusCounter::SelfTestFailures)] = self_test_failures;
  if (run_refused_) {
    mode_ = SafetyMode::Boot;
    supervisor_.damping_actuation(last_q_rad_, out_.actuation);
  }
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
