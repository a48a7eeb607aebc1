// Closed loop: the firmware's reference gait controller trots on the simulated robot.
#include <gtest/gtest.h>

#include <cmath>

#include "quadfx/sim/controllers.hpp"
#include "quadfx/sim/run.hpp"

namespace quadfx::sim {
namespace {

TEST(ReferenceController, TrotsTenSecondsAtHalfAMetrePerSecond) {
  if (!has_reference_controller()) GTEST_SKIP() << "firmware reference controller not built";
  RunConfig c;
  c.controller = "reference";
  c.commands.gait = fw::Gait::Trot;
  c.commands.vx_mps = 0.5f;
  c.commands.freq_hz = 2.0f;
  c.world.mu = 1.0f;
  c.world.combine = CombineMode::Average;
  c.seconds = 10.0;
  const RunResult r = run_episode(c);
  EXPECT_EQ(r.summary.falls, 0) << "fell at " << r.summary.first_fall_s << " s";
  EXPECT_NEAR(r.summary.speed_mps, 0.5, 0.1);
}

}  // namespace
}  // namespace quadfx::sim

namespace quadfx::sim {
namespace {

RunConfig trot_config() {
  RunConfig c;
  c.controller = "reference";
  c.commands.gait = fw::Gait::Trot;
  c.commands.vx_mps = 0.5f;
  c.seconds = 8.0;
  c.world.combine = CombineMode::Multiply;
  return c;
}

// The leg odometry the controller reports (Telemetry::odometry_v_mps, the time series'
// odometry_* columns) against the true base velocity, means over t > 2 s: on a floor where the
// reference gait's feet hold, the two agree (measured within 0.006 m/s at 0.5, 1.0 and -0.5 m/s).
TEST(ReferenceController, LegOdometryFollowsTheTrueVelocityWhereTheFeetHold) {
  if (!has_reference_controller()) GTEST_SKIP() << "firmware reference controller not built";
  for (const float vx : {0.5f, 1.0f, -0.5f}) {
    RunConfig c = trot_config();
    c.world.mu = 1.0f;
    c.commands.vx_mps = vx;
    c.commands.freq_hz = 2.0f;
    const RunResult r = run_episode(c);
    ASSERT_EQ(r.summary.falls, 0) << "vx " << vx;
    double true_x = 0.0, true_y = 0.0, odo_x = 0.0, odo_y = 0.0;
    int n = 0;
    for (const TimeRecord& t : r.series) {
      if (t.t_s <= 2.0) continue;
      true_x += t.vel_yaw_mps[0];
      true_y += t.vel_yaw_mps[1];
      odo_x += t.odometry_v_mps[0];
      odo_y += t.odometry_v_mps[1];
      ++n;
    }
    ASSERT_GT(n, 0);
    EXPECT_NEAR(odo_x / n, true_x / n, 0.02) << "vx " << vx;
    EXPECT_NEAR(odo_y / n, true_y / n, 0.03) << "vx " << vx;
    EXPECT_GT(std::fabs(odo_x / n), 0.8 * std::fabs(vx)) << "vx " << vx << ": odometry not recorded";
  }
}

TEST(ReferenceController, LowFrictionPatchUnderTheRobotRaisesSlip) {
  if (!has_reference_controller()) GTEST_SKIP() << "firmware reference controller not built";
  RunConfig dry = trot_config();
  dry.world.mu = 1.0f;
  RunConfig icy = trot_config();
  icy.world.mu = 1.0f;
  icy.world.patches.push_back({-100.0f, 100.0f, 0.3f});  // the whole walk is on the patch
  const RunResult a = run_episode(dry);
  const RunResult b = run_episode(icy);
  ASSERT_FALSE(b.series.empty());
  EXPECT_FLOAT_EQ(b.series.back().effective_mu, 0.3f);
  EXPECT_FLOAT_EQ(b.effective_mu_start, 0.3f);
  EXPECT_EQ(b.summary.falls, 0);
  EXPECT_GT(b.summary.slip_cm_mean, 2.0 * a.summary.slip_cm_mean)
      << "dry " << a.summary.slip_cm_mean << " cm, icy " << b.summary.slip_cm_mean << " cm";
}

TEST(ReferenceController, CrossingIntoAPatchChangesTheFloorUnderTheFeet) {
  if (!has_reference_controller()) GTEST_SKIP() << "firmware reference controller not built";
  RunConfig c = trot_config();
  c.world.mu = 1.0f;
  c.world.patches.push_back({1.0f, 100.0f, 0.3f});
  const RunResult r = run_episode(c);
  ASSERT_GT(r.series.back().base_pos_m[0], 1.5f) << "did not walk far enough";
  bool before = false, after = false;
  for (const TimeRecord& t : r.series) {
    if (t.base_pos_m[0] < 0.9f) before = before || t.effective_mu == 1.0f;
    if (t.base_pos_m[0] > 1.1f) after = after || t.effective_mu == 0.3f;
  }
  EXPECT_TRUE(before);
  EXPECT_TRUE(after);
}

}  // namespace
}  // namespace quadfx::sim

namespace quadfx::sim {
namespace {

class ReferenceGaitInPlace : public ::testing::TestWithParam<fw::Gait> {};

TEST_P(ReferenceGaitInPlace, WalksTenSecondsWithoutFallingOrWandering) {
  if (!has_reference_controller()) GTEST_SKIP() << "firmware reference controller not built";
  RunConfig c;
  c.controller = "reference";
  c.commands.gait = GetParam();
  c.commands.vx_mps = 0.0f;
  c.seconds = 10.0;
  const RunResult r = run_episode(c);
  EXPECT_EQ(r.summary.falls, 0) << gait_name(GetParam()) << " fell at " << r.summary.first_fall_s << " s";
  EXPECT_LT(std::fabs(r.summary.speed_mps), 0.15) << gait_name(GetParam());
  EXPECT_GT(r.summary.stances, 40u) << gait_name(GetParam()) << ": feet should be stepping";
}

INSTANTIATE_TEST_SUITE_P(AllGaits, ReferenceGaitInPlace,
                         ::testing::Values(fw::Gait::Pronk, fw::Gait::Trot, fw::Gait::Pace, fw::Gait::Bound),
                         [](const ::testing::TestParamInfo<fw::Gait>& info) { return std::string(gait_name(info.param)); });

}  // namespace
}  // namespace quadfx::sim
