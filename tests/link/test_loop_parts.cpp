// Unit tests of the parts of the control loop on their own: the failsafe ladder's state
// machine (app::FailsafeLadder), the frame intake with its lock-free hand-over
// (app::FrameIntake, app::LatestMailbox), the free-running clock (app::FreeRunningClock) and
// the transmit ring (app::TxRing). The loop as a whole: test_control_loop.cpp,
// test_supervisor_limits.cpp (Ladder.*).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <thread>
#include <vector>

#include "quadfx/app/failsafe_ladder.hpp"
#include "quadfx/app/frame_intake.hpp"
#include "quadfx/app/free_running.hpp"
#include "quadfx/app/tx_ring.hpp"
#include "quadfx/fw/robot.hpp"

namespace ql = quadfx::link;
namespace fw = quadfx::fw;
namespace app = quadfx::app;
using app::SafetyMode;

namespace {

fw::Sensors upright() {
  fw::Sensors s;
  s.q_rad = fw::kGo1.default_q_rad;
  return s;  // projected gravity (0, 0, -1), no rates
}

struct FailsafeLadderTest : ::testing::Test {
  app::SafetyConfig cfg{};
  app::FailsafeLadder ladder{cfg};
  fw::Sensors state = upright();

  app::LadderStep valid() { return ladder.step(true, false, state); }
  app::LadderStep missed(int n = 1) {
    app::LadderStep r;
    for (int i = 0; i < n; ++i) r = ladder.step(false, false, state);
    return r;
  }
};

TEST_F(FailsafeLadderTest, BootEndsOnTheFirstValidPeriodWithAControllerResetAndNoBlend) {
  EXPECT_EQ(ladder.mode(), SafetyMode::Boot);
  EXPECT_EQ(missed(3).mode, SafetyMode::Boot);  // no frame yet: Boot, not a failsafe rung
  const app::LadderStep r = valid();
  EXPECT_EQ(r.mode, SafetyMode::Run);
  EXPECT_TRUE(r.back_to_run);
  EXPECT_TRUE(r.reset_controller);
  EXPECT_EQ(r.blend_periods, 0);
  EXPECT_FALSE(valid().back_to_run);  // already in Run
}

TEST_F(FailsafeLadderTest, RefusedRunNeverLeavesBoot) {
  ladder.refuse_run(true);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(valid().mode, SafetyMode::Boot);
  ladder.refuse_run(false);
  EXPECT_EQ(valid().mode, SafetyMode::Run);
  ladder.refuse_run(true);  // back to Boot at once
  EXPECT_EQ(ladder.mode(), SafetyMode::Boot);
}

TEST_F(FailsafeLadderTest, HoldThenStanceThenDampingAsTheOutageLasts) {
  valid();
  EXPECT_EQ(missed().mode, SafetyMode::Hold);
  const app::LadderStep s = missed();
  EXPECT_EQ(s.mode, SafetyMode::Stance);
  EXPECT_TRUE(s.entered_stance);
  EXPECT_FALSE(missed().entered_stance);  // entered once
  // Stance up to stance_max_periods missed periods in all (3 so far), damping beyond.
  EXPECT_EQ(missed(cfg.stance_max_periods - 3).mode, SafetyMode::Stance);
  EXPECT_EQ(missed().mode, SafetyMode::Damping);
  const app::LadderCounts& c = ladder.counts();
  EXPECT_EQ(c.missed_periods, static_cast<std::uint32_t>(cfg.stance_max_periods + 1));
  EXPECT_EQ(c.hold_periods, 1u);
  EXPECT_EQ(c.stance_entries, 1u);
  EXPECT_EQ(c.stance_periods, static_cast<std::uint32_t>(cfg.stance_max_periods - 1));
  EXPECT_EQ(c.damping_entries, 1u);
  EXPECT_EQ(c.damping_periods, 1u);
  EXPECT_EQ(c.fall_damping_entries, 0u);
}

TEST_F(FailsafeLadderTest, RecoveryBlendsOverTheOutageAndResetsOnlyAfterALongOne) {
  valid();
  missed(5);
  app::LadderStep r = valid();
  EXPECT_TRUE(r.back_to_run);
  EXPECT_EQ(r.blend_periods, 5);
  EXPECT_FALSE(r.reset_controller);
  EXPECT_EQ(ladder.counts().stance_recoveries, 1u);
  missed(cfg.reset_after_missed_periods);
  r = valid();
  EXPECT_EQ(r.blend_periods, cfg.recovery_blend_periods);  // 50 missed, at most 40
  EXPECT_TRUE(r.reset_controller);
  missed(cfg.stance_max_periods + 10);
  ASSERT_EQ(ladder.mode(), SafetyMode::Damping);
  r = valid();
  EXPECT_TRUE(r.back_to_run);
  EXPECT_EQ(ladder.counts().recoveries, 1u);  // from damping
}

TEST_F(FailsafeLadderTest, AFallingBodyGoesStraightToDamping) {
  valid();
  missed();
  state.projected_gravity = {{0.0f, std::sin(0.8f), -std::cos(0.8f)}};  // tilted 0.8 rad > 0.7
  EXPECT_TRUE(ladder.falling(state));
  EXPECT_EQ(missed().mode, SafetyMode::Damping);
  EXPECT_EQ(ladder.counts().fall_damping_entries, 1u);
  EXPECT_EQ(ladder.counts().stance_entries, 0u);
  fw::Sensors spinning = upright();
  spinning.omega_body_rad_s[1] = cfg.fall_rate_rad_s + 0.5f;
  EXPECT_TRUE(ladder.falling(spinning));
  spinning.omega_body_rad_s[1] = 0.0f;
  spinning.omega_body_rad_s[2] = 100.0f;  // yaw rate is not a fall
  EXPECT_FALSE(ladder.falling(spinning));
}

TEST_F(FailsafeLadderTest, AFallDuringTheStanceEndsIt) {
  valid();
  missed(4);
  ASSERT_EQ(ladder.mode(), SafetyMode::Stance);
  state.omega_body_rad_s[0] = -20.0f;
  EXPECT_EQ(missed().mode, SafetyMode::Damping);
  EXPECT_EQ(ladder.counts().fall_damping_entries, 1u);
}

TEST_F(FailsafeLadderTest, ALateValidFrameRestartsTheWatchdogButNeverEndsAStance) {
  valid();
  missed();
  // A valid frame for the period before, each period: the link is alive, Hold for ever.
  for (int i = 0; i < 10; ++i) EXPECT_EQ(ladder.step(false, true, state).mode, SafetyMode::Hold) << i;
  missed(2);
  ASSERT_EQ(ladder.mode(), SafetyMode::Stance);
  EXPECT_EQ(ladder.step(false, true, state).mode, SafetyMode::Stance);
  EXPECT_EQ(valid().mode, SafetyMode::Run);  // a fresh one does
}

TEST(FailsafeLadder, WithoutAStanceRungHoldGoesToDampingAndAFallIsNotCountedApart) {
  app::SafetyConfig cfg;
  cfg.stance_max_periods = 0;
  app::FailsafeLadder ladder(cfg);
  fw::Sensors s = upright();
  ladder.step(true, false, s);
  EXPECT_EQ(ladder.step(false, false, s).mode, SafetyMode::Hold);
  s.omega_body_rad_s[0] = 20.0f;
  EXPECT_EQ(ladder.step(false, false, s).mode, SafetyMode::Damping);
  EXPECT_EQ(ladder.counts().fall_damping_entries, 0u);  // every entry is the plain watchdog's
  ladder.reset();
  EXPECT_EQ(ladder.mode(), SafetyMode::Boot);
  EXPECT_EQ(ladder.counts().damping_entries, 0u);
}

TEST(FailsafeLadder, TwoValidPeriodsToRunCountTheStreak) {
  app::SafetyConfig cfg;
  cfg.valid_periods_to_run = 2;
  app::FailsafeLadder ladder(cfg);
  const fw::Sensors s = upright();
  EXPECT_EQ(ladder.step(true, false, s).mode, SafetyMode::Boot);
  EXPECT_EQ(ladder.step(false, false, s).mode, SafetyMode::Boot);  // the streak is broken
  EXPECT_EQ(ladder.step(true, false, s).mode, SafetyMode::Boot);
  EXPECT_EQ(ladder.step(true, false, s).mode, SafetyMode::Run);
}

// ---- frame intake

std::vector<std::uint8_t> wire_of(const ql::SensorFrame& f, std::uint16_t seq) {
  std::uint8_t buf[ql::kMaxWireSize];
  const std::size_t n = ql::encode(f, seq, buf, sizeof buf);
  return {buf, buf + n};
}
std::vector<std::uint8_t> wire_of(const ql::SyncFrame& f, std::uint16_t seq) {
  std::uint8_t buf[ql::kMaxWireSize];
  const std::size_t n = ql::encode(f, seq, buf, sizeof buf);
  return {buf, buf + n};
}

ql::SensorFrame sensor_frame(std::uint32_t tick) {
  ql::SensorFrame f;
  f.tick = tick;
  f.sensors = upright();
  f.commands.vx_mps = 0.001f * static_cast<float>(tick);
  return f;
}

TEST(LatestMailbox, HandsOverTheNewestValueOnceAndReportsASupersededOne) {
  app::LatestMailbox<int> m;
  EXPECT_EQ(m.take(), nullptr);
  m.back() = 1;
  EXPECT_FALSE(m.publish());
  m.back() = 2;
  EXPECT_TRUE(m.publish());  // 1 was never taken
  const int* v = m.take();
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(*v, 2);
  EXPECT_EQ(m.take(), nullptr);  // once
  m.back() = 3;
  EXPECT_FALSE(m.publish());
  m.clear();
  EXPECT_EQ(m.take(), nullptr);
  // The slot the consumer holds is never handed to the producer.
  m.back() = 4;
  m.publish();
  const int* held = m.take();
  for (int i = 5; i < 20; ++i) {
    m.back() = i;
    m.publish();
    EXPECT_EQ(*held, 4);
  }
  EXPECT_EQ(*m.take(), 19);
}

TEST(FrameIntake, PublishesSensorFramesAndStopsAtEachSync) {
  app::FrameIntake in;
  std::vector<std::uint8_t> bytes = wire_of(sensor_frame(7), 3);
  const std::vector<std::uint8_t> sync = wire_of(ql::SyncFrame{7, 0}, 4);
  bytes.insert(bytes.end(), sync.begin(), sync.end());
  const std::vector<std::uint8_t> next = wire_of(sensor_frame(8), 5);
  bytes.insert(bytes.end(), next.begin(), next.end());
  const std::uint8_t* p = bytes.data();
  std::size_t n = bytes.size();
  ql::SyncFrame s;
  ASSERT_EQ(in.feed(p, n, s), app::FrameIntake::Fed::Sync);
  EXPECT_EQ(s.tick, 7u);
  EXPECT_EQ(n, next.size());  // consumed up to and including the Sync
  const app::PendingFrame* f = in.take();
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->frame.tick, 7u);
  EXPECT_EQ(f->seq, 3u);
  EXPECT_EQ(in.feed(p, n, s), app::FrameIntake::Fed::Done);
  EXPECT_EQ(n, 0u);
  EXPECT_EQ(in.take()->frame.tick, 8u);
  EXPECT_EQ(in.late_frames(), 0u);
}

TEST(FrameIntake, RefusesFramesNotAfterTheLastUsedTickAndCountsSupersededOnes) {
  app::FrameIntake in;
  ql::SyncFrame s;
  auto feed = [&](const std::vector<std::uint8_t>& b) {
    const std::uint8_t* p = b.data();
    std::size_t n = b.size();
    return in.feed(p, n, s);
  };
  feed(wire_of(sensor_frame(10), 1));
  in.mark_used(in.take()->frame.tick);
  feed(wire_of(sensor_frame(10), 2));  // same tick as the one used: late
  feed(wire_of(sensor_frame(9), 3));   // older: late
  EXPECT_EQ(in.take(), nullptr);
  EXPECT_EQ(in.late_frames(), 2u);
  feed(wire_of(sensor_frame(11), 4));
  feed(wire_of(sensor_frame(12), 5));  // 11 superseded before use
  EXPECT_EQ(in.late_frames(), 3u);
  EXPECT_EQ(in.take()->frame.tick, 12u);
  // A board-to-host frame sent to the board.
  ql::ActuationFrame a;
  std::uint8_t buf[ql::kMaxWireSize];
  const std::size_t n = ql::encode(a, 6, buf, sizeof buf);
  feed({buf, buf + n});
  EXPECT_EQ(in.type_errors(), 1u);
  in.reset();
  EXPECT_EQ(in.late_frames(), 0u);
  EXPECT_EQ(in.type_errors(), 0u);
  feed(wire_of(sensor_frame(3), 7));  // after reset no tick is used yet
  EXPECT_EQ(in.take()->frame.tick, 3u);
}

TEST(FrameIntake, OfferedFramesNumberOnFromTheLastOne) {
  app::FrameIntake in;
  ql::SyncFrame s;
  const std::vector<std::uint8_t> b = wire_of(sensor_frame(1), 41);
  const std::uint8_t* p = b.data();
  std::size_t n = b.size();
  in.feed(p, n, s);
  in.take();
  in.offer(sensor_frame(2));
  EXPECT_EQ(in.take()->seq, 42u);
  in.offer(sensor_frame(2));  // no tick check for the in-process bridge
  EXPECT_EQ(in.take()->seq, 43u);
}

// Two threads, a producer publishing frames whose every field is derived from one number and
// a consumer taking them: every frame taken is whole (all fields from the same number) and the
// numbers only increase.
TEST(FrameIntake, ConcurrentProducerAndConsumerNeverSeeATornFrame) {
  app::LatestMailbox<app::PendingFrame> m;
  constexpr std::uint32_t kFrames = 200000;
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (std::uint32_t k = 1; k <= kFrames; ++k) {
      app::PendingFrame& f = m.back();
      f.frame.tick = k;
      for (int j = 0; j < fw::kNumJoints; ++j) {
        f.frame.sensors.q_rad[j] = static_cast<float>(k);
        f.frame.sensors.qd_rad_s[j] = static_cast<float>(k);
      }
      f.frame.commands.vx_mps = static_cast<float>(k);
      f.seq = static_cast<std::uint16_t>(k);
      m.publish();
    }
    done = true;
  });
  std::uint32_t taken = 0, torn = 0, last = 0, backwards = 0;
  while (!done.load() || taken == 0) {
    const app::PendingFrame* f = m.take();
    if (!f) continue;
    ++taken;
    const std::uint32_t k = f->frame.tick;
    bool whole = f->frame.commands.vx_mps == static_cast<float>(k) && f->seq == static_cast<std::uint16_t>(k);
    for (int j = 0; j < fw::kNumJoints; ++j)
      whole = whole && f->frame.sensors.q_rad[j] == static_cast<float>(k) && f->frame.sensors.qd_rad_s[j] == static_cast<float>(k);
    if (!whole) ++torn;
    if (k <= last) ++backwards;
    last = k;
  }
  producer.join();
  EXPECT_GT(taken, 0u);
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
}

// ---- free-running periods and the transmit ring

/// A controller that advances the timer while it steps: a period that takes longer than one.
class SlowController final : public fw::Controller {
 public:
  void reset() noexcept override {}
  void step(const fw::Sensors&, const fw::Commands&, fw::Actuation&) noexcept override {
    for (int i = 0; i < boundaries_per_step; ++i) clock->on_timer();
  }
  const fw::Telemetry& telemetry() const noexcept override { return telemetry_; }
  app::FreeRunningClock* clock = nullptr;
  int boundaries_per_step = 0;

 private:
  fw::Telemetry telemetry_{};
};

TEST(FreeRunningClock, RunsOnePeriodPerBoundaryAndCountsOverruns) {
  SlowController ctrl;
  // On time: one period per boundary, the tick is the boundary's number.
  app::FreeRunningClock on_time;
  app::ControlLoop loop2(ctrl, fw::kGo1, nullptr, nullptr);
  ctrl.clock = &on_time;
  EXPECT_FALSE(on_time.run_due(loop2));  // nothing due
  for (int k = 1; k <= 10; ++k) {
    on_time.on_timer();
    EXPECT_TRUE(on_time.run_due(loop2));
    EXPECT_FALSE(on_time.run_due(loop2));
    EXPECT_EQ(loop2.last_output().tick, static_cast<std::uint32_t>(k));
  }
  EXPECT_EQ(on_time.periods(), 10u);
  EXPECT_EQ(on_time.overruns(), 0u);
  EXPECT_EQ(on_time.skipped(), 0u);
  // Periods that step the controller (Run) take 3 boundaries each: every one overruns, and
  // the next runs once for the newest boundary (2 skipped each time).
  loop2.run_period(upright(), fw::Commands{}, 1000);  // to Run (boundaries untouched: 0 per step)
  ASSERT_EQ(loop2.mode(), SafetyMode::Run);
  ctrl.boundaries_per_step = 3;
  on_time.on_timer();
  ASSERT_TRUE(on_time.run_due(loop2));  // Hold (no frame) steps the controller: overrun
  EXPECT_EQ(on_time.overruns(), 1u);
  ASSERT_TRUE(on_time.run_due(loop2));  // once, for the newest boundary: Stance, no step
  EXPECT_EQ(on_time.skipped(), 2u);
  EXPECT_EQ(on_time.overruns(), 1u);
  EXPECT_EQ(loop2.last_output().tick, on_time.boundaries());
  EXPECT_FALSE(on_time.run_due(loop2));
}

TEST(TxRing, QueuesWholeFramesAndDropsWhatDoesNotFit) {
  app::TxRing<16> ring;
  const std::uint8_t a[10] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  EXPECT_TRUE(ring.push(a, 10));
  EXPECT_FALSE(ring.push(a, 7));  // 6 free: not in part
  EXPECT_EQ(ring.dropped(), 1u);
  EXPECT_TRUE(ring.push(a, 6));
  std::vector<std::uint8_t> out;
  std::uint8_t b;
  while (ring.pop(b)) out.push_back(b);
  ASSERT_EQ(out.size(), 16u);
  EXPECT_EQ(out[9], 10);
  EXPECT_EQ(out[10], 1);
  EXPECT_TRUE(ring.empty());
  for (int i = 0; i < 5; ++i) {  // wraps around the end of the buffer
    EXPECT_TRUE(ring.push(a, 10)) << i;
    std::uint8_t first = 0, last = 0;
    ASSERT_TRUE(ring.pop(first));
    while (ring.pop(b)) last = b;
    EXPECT_EQ(first, 1);
    EXPECT_EQ(last, 10);
  }
}

TEST(TxRing, IsTheLoopsTransmitPath) {
  struct Null final : fw::Controller {
    void reset() noexcept override {}
    void step(const fw::Sensors&, const fw::Commands&, fw::Actuation&) noexcept override {}
    const fw::Telemetry& telemetry() const noexcept override { return t; }
    fw::Telemetry t{};
  } ctrl;
  app::TxRing<1024> ring;
  app::ControlLoop loop(ctrl, fw::kGo1, &app::TxRing<1024>::tx, &ring);
  loop.run_period(5, false);
  ql::FrameDecoder dec;
  std::uint8_t b;
  int actuations = 0, telemetry = 0;
  while (ring.pop(b)) {
    if (dec.push(b) != ql::FrameDecoder::Result::Frame) continue;
    actuations += dec.frame().type == ql::FrameType::Actuation;
    telemetry += dec.frame().type == ql::FrameType::Telemetry;
  }
  EXPECT_EQ(actuations, 1);
  EXPECT_EQ(telemetry, 1);
}

}  // namespace
