// Unit tests of the board's control loop: which frame a period uses (late, newest, reset,
// stop), telemetry, counters, hold.
#include "control_loop_fixture.hpp"

using namespace control_loop_test;  // NOLINT(google-build-using-namespace): the fixture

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
