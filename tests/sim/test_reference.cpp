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
