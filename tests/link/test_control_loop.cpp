// Unit tests of the board's control loop and safety supervisor (host build of firmware/app).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "quadfx/app/control_loop.hpp"
#include "quadfx/app/safety.hpp"
#include "quadfx/fw/robot.hpp"

namespace ql = quadfx::link;
namespace fw = quadfx::fw;
namespace app = quadfx::app;
using ql::SafetyMode;
using ql::StatusCounter;

namespace {

/// A controller that reports what it was given and outputs a configurable command.
class FakeController final : public fw::Controller {
 public:
  void reset() noexcept override {
    ++resets;
    steps = 0;
    telemetry_ = fw::Telemetry{};
  }
  void step(const fw::Sensors& s, const fw::Commands& c, fw::Actuation& out) noexcept override {
    ++steps;
    ++total_steps;
    last_sensors = s;
    last_commands = c;
    if (steps % fw::Rates::kDecimation == 1) ++telemetry_.policy_steps;
    for (int j = 0; j < fw::kNumJoints; ++j) {
      out.q_des_rad[j] = s.q_rad[j] + q_offset_rad;
      out.qd_des_rad_s[j] = 0.0f;
      out.kp_nm_rad[j] = kp;
      out.kd_nm_s_rad[j] = 0.5f;
      out.tau_ff_nm[j] = tau_ff;
    }
    if (emit_nan) out.q_des_rad[3] = std::numeric_limits<float>::quiet_NaN();
  }
  const fw::Telemetry& telemetry() const noexcept override { return telemetry_; }

  int resets = 0, steps = 0, total_steps = 0;
  fw::Sensors last_sensors{};
  fw::Commands last_commands{};
  float q_offset_rad = 0.01f;
  float kp = 20.0f;
  float tau_ff = 0.0f;
  bool emit_nan = false;

 private:
  fw::Telemetry telemetry_{};
};

struct Wire {
  std::vector<std::uint8_t> bytes;
  static void tx(void* ctx, const std::uint8_t* d, std::size_t n) {
    auto* w = static_cast<Wire*>(ctx);
    w->bytes.insert(w->bytes.end(), d, d + n);
  }
  /// Decodes everything sent so far; returns the actuation frames, clears the buffer.
  std::vector<ql::ActuationFrame> actuations(std::vector<ql::TelemetryFrame>* tel = nullptr) {
    std::vector<ql::ActuationFrame> out;
    for (std::uint8_t b : bytes) {
      if (dec.push(b) != ql::FrameDecoder::Result::Frame) continue;
      const auto& f = dec.frame();
      if (f.type == ql::FrameType::Actuation) {
        ql::ActuationFrame a;
        EXPECT_TRUE(ql::decode_body(f.body, f.body_size, a));
        out.push_back(a);
      } else if (f.type == ql::FrameType::Telemetry && tel) {
        ql::TelemetryFrame t;
        EXPECT_TRUE(ql::decode_body(f.body, f.body_size, t));
        tel->push_back(t);
      }
    }
    bytes.clear();
    return out;
  }
  ql::FrameDecoder dec;
};

fw::Sensors standing() {
  fw::Sensors s;
  s.q_rad = fw::kGo1.default_q_rad;
  return s;
}

class Host {
 public:
  /// Encodes a sensor frame (optionally) and the sync for `tick`, feeds them to the loop.
  void period(app::ControlLoop& loop, std::uint32_t tick, const fw::Sensors* s,
              const fw::Commands& c = fw::Commands{}, std::uint8_t flags = 0) {
    std::uint8_t buf[ql::kMaxWireSize];
    if (s) {
      ql::SensorFrame f;
      f.tick = tick;
      f.flags = flags;
      f.sensors = *s;
      f.commands = c;
      const std::size_t n = ql::encode(f, seq++, buf, sizeof buf);
      loop.receive(buf, n);
    }
    const std::size_t n = ql::encode(ql::SyncFrame{tick}, seq++, buf, sizeof buf);
    loop.receive(buf, n);
  }
  std::uint16_t seq = 0;
};

/// Two valid frames to leave boot / damping (hysteresis), so the tests can tell 1 from 2.
/// Without the stance rung and the recovery blend: the watchdog's hold / damping alone.
app::LoopConfig two_frame_recovery() {
  app::LoopConfig c;
  c.safety.valid_periods_to_run = 2;
  c.safety.stance_max_periods = 0;
  c.safety.recovery_blend_periods = 0;
  return c;
}

struct ControlLoopTest : ::testing::Test {
  FakeController ctrl;
  Wire wire;
  app::ControlLoop loop{ctrl, fw::kGo1, &Wire::tx, &wire, two_frame_recovery()};
  Host host;
  fw::Sensors s = standing();
  std::uint32_t tick = 0;

  void valid(int n, const fw::Commands& c = fw::Commands{}) {
    for (int i = 0; i < n; ++i) host.period(loop, ++tick, &s, c);
  }
  void missed(int n) {
    for (int i = 0; i < n; ++i) host.period(loop, ++tick, nullptr);
  }
};

bool is_damping(const fw::Actuation& a, float kd) {
  for (int j = 0; j < fw::kNumJoints; ++j)
    if (a.kp_nm_rad[j] != 0.0f || a.kd_nm_s_rad[j] != kd || a.tau_ff_nm[j] != 0.0f ||
        a.qd_des_rad_s[j] != 0.0f)
      return false;
  return true;
}

}  // namespace

TEST_F(ControlLoopTest, BootsInDampingThenRunsAfterTwoValidFrames) {
  const float kd = loop.supervisor().config().damping_kd_nm_s_rad;
  valid(1);
  auto out = wire.actuations();
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].mode, SafetyMode::Boot);
  EXPECT_TRUE(is_damping(out[0].actuation, kd));
  EXPECT_EQ(ctrl.total_steps, 0);
  valid(1);
  out = wire.actuations();
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].mode, SafetyMode::Run);
  EXPECT_EQ(out[0].tick, 2u);
  EXPECT_EQ(ctrl.total_steps, 1);
  EXPECT_FLOAT_EQ(out[0].actuation.kp_nm_rad[0], 20.0f);
  EXPECT_TRUE(out[0].flags & ql::kActuationFlagFresh);
  EXPECT_TRUE(out[0].flags & ql::kActuationFlagPolicyTick);
  EXPECT_EQ(out[0].counters[static_cast<int>(StatusCounter::Recoveries)], 0u);  // boot is not a recovery
  EXPECT_EQ(out[0].counters[static_cast<int>(StatusCounter::Steps)], 1u);
}

TEST_F(ControlLoopTest, OneMissedPeriodHoldsTwoGoToDampingAndRecovers) {
  const float kd = loop.supervisor().config().damping_kd_nm_s_rad;
  valid(5);
  const auto before = wire.actuations().back();
  const int steps_at_hold = ctrl.total_steps;
  missed(1);
  EXPECT_EQ(ctrl.total_steps, steps_at_hold + 1);  // the gait keeps time through one lost frame
  auto out = wire.actuations();
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].mode, SafetyMode::Hold);
  EXPECT_EQ(out[0].actuation.q_des_rad, before.actuation.q_des_rad);
  EXPECT_EQ(out[0].actuation.kp_nm_rad, before.actuation.kp_nm_rad);
  missed(3);
  out = wire.actuations();
  ASSERT_EQ(out.size(), 3u);
  for (const auto& a : out) {
    EXPECT_EQ(a.mode, SafetyMode::Damping);
    EXPECT_TRUE(is_damping(a.actuation, kd));
  }
  EXPECT_EQ(loop.counter(StatusCounter::DampingEntries), 1u);
  EXPECT_EQ(loop.counter(StatusCounter::MissedPeriods), 4u);
  const int steps_before = ctrl.total_steps;
  const int resets_before = ctrl.resets;
  valid(1);
  EXPECT_EQ(loop.mode(), SafetyMode::Damping);  // one valid frame is not enough
  EXPECT_EQ(ctrl.total_steps, steps_before);
  valid(1);
  EXPECT_EQ(loop.mode(), SafetyMode::Run);
  EXPECT_EQ(ctrl.total_steps, steps_before + 1);
  EXPECT_EQ(ctrl.resets, resets_before);  // a short outage resumes the controller
  EXPECT_EQ(loop.counter(StatusCounter::Recoveries), 1u);
  out = wire.actuations();
  EXPECT_EQ(out.back().counters[static_cast<int>(StatusCounter::Recoveries)], 1u);
  EXPECT_EQ(out.back().counters[static_cast<int>(StatusCounter::DampingEntries)], 1u);
}

TEST_F(ControlLoopTest, LongOutageResetsControllerOnRecovery) {
  valid(5);
  const int resets = ctrl.resets;
  missed(loop.supervisor().config().reset_after_missed_periods);
  valid(2);
  EXPECT_EQ(loop.mode(), SafetyMode::Run);
  EXPECT_EQ(ctrl.resets, resets + 1);
  EXPECT_EQ(ctrl.steps, 1);  // stepped once since the reset
}

TEST_F(ControlLoopTest, NanBurstDrivesDampingAndLoopRecovers) {
  valid(10);
  fw::Sensors bad = s;
  bad.qd_rad_s[7] = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < 20; ++i) host.period(loop, ++tick, &bad);
  EXPECT_EQ(loop.mode(), SafetyMode::Damping);
  EXPECT_EQ(loop.counter(StatusCounter::SensorNanRejects), 20u);
  EXPECT_EQ(loop.counter(StatusCounter::DampingEntries), 1u);
  for (int i = 0; i < 20; ++i) EXPECT_TRUE(std::isfinite(ctrl.last_sensors.qd_rad_s[7]));
  valid(3);
  EXPECT_EQ(loop.mode(), SafetyMode::Run);
  EXPECT_EQ(loop.counter(StatusCounter::Recoveries), 1u);
  // Infinity is rejected the same way.
  bad = s;
  bad.omega_body_rad_s[2] = std::numeric_limits<float>::infinity();
  host.period(loop, ++tick, &bad);
  EXPECT_EQ(loop.counter(StatusCounter::SensorNanRejects), 21u);
  EXPECT_EQ(loop.mode(), SafetyMode::Hold);
}

TEST_F(ControlLoopTest, OutOfRangeSensorsRejected) {
  valid(3);
  const int steps = ctrl.total_steps;
  fw::Sensors bad = s;
  bad.q_rad[2] = 1.0f;  // calf range is -2.697 .. -0.916
  host.period(loop, ++tick, &bad);
  bad = s;
  bad.projected_gravity = {0.0f, 0.0f, -3.0f};
  host.period(loop, ++tick, &bad);
  bad = s;
  bad.qd_rad_s[0] = 500.0f;
  host.period(loop, ++tick, &bad);
  EXPECT_EQ(loop.counter(StatusCounter::SensorRangeRejects), 3u);
  EXPECT_EQ(ctrl.total_steps, steps + 1);           // one hold step, on the last valid frame
  EXPECT_EQ(ctrl.last_sensors.q_rad, s.q_rad);      // never on a rejected one
  EXPECT_EQ(ctrl.last_sensors.qd_rad_s, s.qd_rad_s);
  EXPECT_EQ(loop.mode(), SafetyMode::Damping);
}

TEST_F(ControlLoopTest, CommandsClampedToRobotRanges) {
  valid(2);
  fw::Commands c;
  c.vx_mps = 10.0f;
  c.vy_mps = -5.0f;
  c.freq_hz = 0.1f;
  c.com_height_offset_m = -1.0f;
  c.swing_height_m = 0.08f;  // in range
  valid(1, c);
  EXPECT_FLOAT_EQ(ctrl.last_commands.vx_mps, 3.0f);
  EXPECT_FLOAT_EQ(ctrl.last_commands.vy_mps, -1.0f);
  EXPECT_FLOAT_EQ(ctrl.last_commands.freq_hz, 1.5f);
  EXPECT_FLOAT_EQ(ctrl.last_commands.com_height_offset_m, -0.45f);
  EXPECT_FLOAT_EQ(ctrl.last_commands.swing_height_m, 0.08f);
  EXPECT_EQ(loop.counter(StatusCounter::CommandClamps), 4u);
  c = fw::Commands{};
  c.wz_rad_s = std::numeric_limits<float>::quiet_NaN();
  c.gait = static_cast<fw::Gait>(7);
  valid(1, c);
  EXPECT_EQ(ctrl.last_commands.wz_rad_s, 0.0f);
  EXPECT_EQ(ctrl.last_commands.gait, fw::Gait::Trot);
  EXPECT_EQ(loop.counter(StatusCounter::CommandRejects), 2u);
  EXPECT_EQ(loop.mode(), SafetyMode::Run);  // bad commands do not stop the robot
}

TEST_F(ControlLoopTest, TorquesAndTargetsClamped) {
  ctrl.q_offset_rad = 2.0f;  // 20 Nm/rad * 2 rad = 40 Nm > 23.7 / 33.5 Nm
  valid(3);
  const auto a = wire.actuations().back().actuation;
  for (int j = 0; j < fw::kNumJoints; ++j) {
    const auto& lim = fw::kGo1.limits[j % 3];
    EXPECT_GE(a.q_des_rad[j], lim.q_min_rad);
    EXPECT_LE(a.q_des_rad[j], lim.q_max_rad);
    const float tau = a.kp_nm_rad[j] * (a.q_des_rad[j] - s.q_rad[j]) +
                      a.kd_nm_s_rad[j] * (a.qd_des_rad_s[j] - s.qd_rad_s[j]) + a.tau_ff_nm[j];
    EXPECT_LE(std::fabs(tau), lim.tau_max_nm * 1.0001f) << "joint " << j;
  }
  EXPECT_GT(loop.counter(StatusCounter::TorqueClamps), 0u);
  EXPECT_GT(loop.counter(StatusCounter::PositionClamps), 0u);  // calf: -1.5 + 2 > -0.916
  ctrl.q_offset_rad = 0.0f;
  ctrl.tau_ff = 100.0f;
  ctrl.kp = 500.0f;
  valid(1);
  const auto b = wire.actuations().back().actuation;
  EXPECT_FALSE(loop.supervisor().check_actuation(s, b));
  for (int j = 0; j < fw::kNumJoints; ++j) {
    const float tau_max = fw::kGo1.limits[j % 3].tau_max_nm;
    EXPECT_LE(b.tau_ff_nm[j], tau_max);
    EXPECT_GT(b.tau_ff_nm[j], 0.999f * tau_max);  // the feed-forward alone uses the whole limit
    EXPECT_FLOAT_EQ(b.kp_nm_rad[j], loop.supervisor().config().kp_max_nm_rad);
  }
}

TEST_F(ControlLoopTest, ControllerNanOutputReplacedByDamping) {
  valid(3);
  ctrl.emit_nan = true;
  valid(1);
  const auto a = wire.actuations().back();
  EXPECT_TRUE(is_damping(a.actuation, loop.supervisor().config().damping_kd_nm_s_rad));
  EXPECT_EQ(loop.counter(StatusCounter::ControllerFaults), 1u);
  for (float q : a.actuation.q_des_rad) EXPECT_TRUE(std::isfinite(q));
}

TEST_F(ControlLoopTest, CorruptedFramesRejectedAndCounted) {
  valid(3);
  const int steps = ctrl.total_steps;
  std::uint8_t buf[ql::kMaxWireSize];
  ql::SensorFrame f;
  f.tick = ++tick;
  f.sensors = s;
  std::size_t n = ql::encode(f, host.seq++, buf, sizeof buf);
  buf[40] ^= 0x10;  // one bit flip inside the frame
  loop.receive(buf, n);
  n = ql::encode(ql::SyncFrame{tick}, host.seq++, buf, sizeof buf);
  loop.receive(buf, n);
  EXPECT_EQ(ctrl.total_steps, steps + 1);  // a hold step on the last valid frame
  EXPECT_EQ(ctrl.last_sensors.q_rad, s.q_rad);
  EXPECT_EQ(loop.mode(), SafetyMode::Hold);
  valid(1);
  const auto out = wire.actuations().back();
  EXPECT_EQ(out.counters[static_cast<int>(StatusCounter::CrcErrors)] +
                out.counters[static_cast<int>(StatusCounter::FramingErrors)],
            1u);
  EXPECT_EQ(out.counters[static_cast<int>(StatusCounter::SeqGaps)], 1u);  // the lost frame
  EXPECT_EQ(out.counters[static_cast<int>(StatusCounter::FramesOk)], 2u * 4u + 1u);
  EXPECT_EQ(out.sensor_seq, static_cast<std::uint16_t>(host.seq - 2));
}

TEST_F(ControlLoopTest, LateFrameNotUsedForTheWrongPeriod) {
  valid(3);
  const int steps = ctrl.total_steps;
  // Frame for tick+1 arrives after its sync (delayed): that period misses, the frame is late.
  ++tick;
  host.period(loop, tick, nullptr);
  std::uint8_t buf[ql::kMaxWireSize];
  ql::SensorFrame f;
  f.tick = tick;
  f.sensors = s;
  std::size_t n = ql::encode(f, host.seq++, buf, sizeof buf);
  loop.receive(buf, n);
  // Next period's frame arrives on time and supersedes it.
  valid(1);
  EXPECT_EQ(ctrl.total_steps, steps + 2);  // the hold step and the fresh one
  EXPECT_EQ(loop.counter(StatusCounter::LateSensorFrames), 1u);
  EXPECT_EQ(loop.counter(StatusCounter::MissedPeriods), 1u);
  EXPECT_EQ(loop.mode(), SafetyMode::Run);
  // A delayed frame for a past tick, alone before a sync, is late too.
  f.tick = tick - 1;
  n = ql::encode(f, host.seq++, buf, sizeof buf);
  loop.receive(buf, n);
  EXPECT_EQ(loop.counter(StatusCounter::LateSensorFrames), 2u);
}

TEST_F(ControlLoopTest, FreeRunningPeriodUsesNewestFrame) {
  std::uint8_t buf[ql::kMaxWireSize];
  for (std::uint32_t t = 1; t <= 3; ++t) {
    ql::SensorFrame f;
    f.tick = 1000 + t;  // free running: the sensor tick need not match the timer's
    f.sensors = s;
    loop.receive(buf, ql::encode(f, host.seq++, buf, sizeof buf));
    loop.run_period(t, false);
  }
  EXPECT_EQ(loop.mode(), SafetyMode::Run);
  EXPECT_EQ(ctrl.total_steps, 2);
  loop.run_period(4, false);
  EXPECT_EQ(loop.mode(), SafetyMode::Hold);
}

TEST_F(ControlLoopTest, ResetFlagResetsController) {
  valid(3);
  const int resets = ctrl.resets;
  host.period(loop, ++tick, &s, fw::Commands{}, ql::kSensorFlagResetController);
  EXPECT_EQ(ctrl.resets, resets + 1);
}

TEST_F(ControlLoopTest, TelemetryFollowsEveryActuation) {
  std::uint32_t fake = 0;
  static std::uint32_t* counter_state = &fake;
  counter_state = &fake;
  loop.set_counter([]() -> std::uint32_t { return *counter_state += 10; });
  valid(4);
  std::vector<ql::TelemetryFrame> tel;
  const auto out = wire.actuations(&tel);
  ASSERT_EQ(out.size(), 4u);
  ASSERT_EQ(tel.size(), 4u);
  EXPECT_EQ(tel.back().tick, out.back().tick);
  EXPECT_GT(tel.back().stages[static_cast<int>(ql::Stage::Total)], 0u);
  EXPECT_GT(tel.back().stages[static_cast<int>(ql::Stage::Controller)], 0u);
  EXPECT_GT(tel.back().stages[static_cast<int>(ql::Stage::LinkTx)], 0u);
  EXPECT_EQ(tel.back().telemetry.policy_steps, 1u);
}

TEST_F(ControlLoopTest, StopSyncEndsTheSessionWithoutAPeriod) {
  valid(3);
  const auto periods = loop.counter(StatusCounter::Periods);
  std::uint8_t buf[ql::kMaxWireSize];
  const std::size_t n = ql::encode(ql::SyncFrame{++tick, ql::kSyncFlagStop}, host.seq++, buf, sizeof buf);
  EXPECT_FALSE(loop.stop_requested());
  loop.receive(buf, n);
  EXPECT_TRUE(loop.stop_requested());
  EXPECT_EQ(loop.counter(StatusCounter::Periods), periods);
}

TEST_F(ControlLoopTest, NarrowCounterDifferencesWrap) {
  // A 24-bit counter (the MPS2 SysTick) wrapping inside a period still gives small counts.
  static std::uint32_t value = 0;
  value = 0x00FFFF00u;
  loop.set_counter([]() -> std::uint32_t { return (value += 0x40u) & 0x00FFFFFFu; }, 0x00FFFFFFu);
  valid(3);
  std::vector<ql::TelemetryFrame> tel;
  wire.actuations(&tel);
  ASSERT_FALSE(tel.empty());
  for (const auto& t : tel) EXPECT_LT(t.stages[static_cast<int>(ql::Stage::Total)], 0x1000u);
}

TEST_F(ControlLoopTest, HoldRepeatsLastOutputWhenStepOnHoldOff) {
  app::LoopConfig cfg;
  cfg.safety.step_on_hold = false;
  FakeController c2;
  Wire w2;
  app::ControlLoop l2(c2, fw::kGo1, &Wire::tx, &w2, cfg);
  Host h2;
  for (std::uint32_t t = 1; t <= 4; ++t) h2.period(l2, t, &s);
  const int steps = c2.total_steps;
  h2.period(l2, 5, nullptr);
  EXPECT_EQ(l2.mode(), SafetyMode::Hold);
  EXPECT_EQ(c2.total_steps, steps);
}

TEST(ControlLoopDefaults, OneValidFrameRunsAndTwoMissedHoldAStance) {
  FakeController c;
  Wire w;
  app::ControlLoop l(c, fw::kGo1, &Wire::tx, &w);
  EXPECT_EQ(l.supervisor().config().valid_periods_to_run, 1);
  EXPECT_EQ(l.supervisor().config().missed_periods_to_damping, 2);
  Host h;
  const fw::Sensors s = standing();
  h.period(l, 1, &s);
  EXPECT_EQ(l.mode(), SafetyMode::Run);
  h.period(l, 2, nullptr);
  h.period(l, 3, nullptr);
  EXPECT_EQ(l.mode(), SafetyMode::Stance);
  EXPECT_EQ(l.counter(StatusCounter::StanceEntries), 1u);
  h.period(l, 4, &s);
  EXPECT_EQ(l.mode(), SafetyMode::Run);
  EXPECT_EQ(l.counter(StatusCounter::StanceRecoveries), 1u);
  EXPECT_EQ(l.counter(StatusCounter::Recoveries), 0u);
  EXPECT_EQ(l.counter(StatusCounter::HoldPeriods), 1u);
  EXPECT_EQ(l.counter(StatusCounter::StancePeriods), 1u);
}

TEST_F(ControlLoopTest, LateFrameKeepsWatchdogAliveButIsNotFresh) {
  valid(4);
  // Period tick+1: its frame arrives after the sync (late). Period tick+2: nothing fresh, but
  // the late frame was received: hold (stepping on it), not damping.
  ++tick;
  host.period(loop, tick, nullptr);
  EXPECT_EQ(loop.mode(), SafetyMode::Hold);
  fw::Sensors late_s = s;
  late_s.q_rad[0] += 0.01f;
  std::uint8_t buf[ql::kMaxWireSize];
  ql::SensorFrame f;
  f.tick = tick;
  f.sensors = late_s;
  loop.receive(buf, ql::encode(f, host.seq++, buf, sizeof buf));
  host.period(loop, ++tick, nullptr);
  EXPECT_EQ(loop.mode(), SafetyMode::Hold);
  EXPECT_EQ(ctrl.last_sensors.q_rad[0], late_s.q_rad[0]);  // the hold step used the late data
  EXPECT_EQ(loop.counter(StatusCounter::DampingEntries), 0u);
  host.period(loop, ++tick, nullptr);  // now two periods with nothing received
  EXPECT_EQ(loop.mode(), SafetyMode::Damping);
}
