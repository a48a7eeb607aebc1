// Unit tests of the board's control loop and safety supervisor (host build of firmware/app):
// the failsafe ladder, the checks and clamps.
#include "control_loop_fixture.hpp"

using namespace control_loop_test;  // NOLINT(google-build-using-namespace): the fixture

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
