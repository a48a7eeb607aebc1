// Closed loop: the robot stands 10 s at the default pose (PD to the default pose).
#include <gtest/gtest.h>

#include <cmath>

#include "quadfx/sim/run.hpp"

namespace quadfx::sim {
namespace {

TEST(Standing, TenSecondsAtTheDefaultPoseHoldsTheNominalHeight) {
  RunConfig c;
  c.controller = "stand";
  c.commands.vx_mps = 0.0f;
  c.seconds = 10.0;
  c.metrics.skip_s = 1.0;
  const RunResult r = run_episode(c);
  ASSERT_EQ(r.summary.falls, 0);
  ASSERT_FALSE(r.series.empty());
  const float nominal = fw::kGo1.nominal_base_height_m;
  EXPECT_NEAR(r.summary.base_height_mean_m, nominal, 0.01) << "nominal " << nominal;
  const TimeRecord& first = r.series.front();
  const TimeRecord& last = r.series.back();
  EXPECT_NEAR(last.base_pos_m[2], nominal, 0.01);
  const double drift = std::hypot(last.base_pos_m[0] - first.base_pos_m[0], last.base_pos_m[1] - first.base_pos_m[1]);
  EXPECT_LT(drift, 0.02);
  EXPECT_NEAR(r.summary.contact_agreement, 1.0, 1e-9);  // all four feet down all the time
  EXPECT_LT(r.summary.slip_cm_mean, 0.05);
}

}  // namespace
}  // namespace quadfx::sim
