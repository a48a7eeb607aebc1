// The headline claims of the shipped networks, closed loop: each test fails when its claim
// breaks. Every run goes the way quadfx-sim run goes: run_episode -> LoopBridge ->
// app::ControlLoop (the board's supervisor) -> the fixed-point generated networks.
//
// Motor strength is drawn per seed in 0.9 .. 1.1 (as measure_targets.py does), so seeds differ.
// Spread measured through this path (quadfx-sim run ... --motor-strength 0.9:1.1):
//   speed     policy, trot 1.5 m/s 3 Hz, 10 s, seeds 1-5: 1.649 .. 1.663 m/s, no falls
//   CoM       policy, trot 1.0 m/s 3 Hz, mu 1.0, 10 s, seeds 1-3 against offset 0: -0.10 m moves
//             the base -8.2 cm, -0.06 m -5.3 cm, -0.03 m -2.7 cm, +0.03 m +2.7 cm, no falls
//   slip      trot 0.5 m/s 2 Hz on mu 0.2 (multiply), 12 s, 10 seeds pooled, adaptive / fixed
//             height: seeds 1-10 4.445 / 6.088 cm (ratio 0.730), seeds 11-20 0.681, 21-30
//             0.952; CoM offset -0.098 m, speed 0.577 / 0.589 m/s. The decision table lowers
//             the body only at 0.5 m/s (its sweep finds no slip gain at 1.0 - 2.0 m/s)
//   settling  adaptive, trot 1.0 m/s 2.5 Hz, floor switch at 5 s, seeds 1-5: 1.0 -> 0.2 within
//             0.1 after 0.32 .. 0.36 s, seed 3 after 2.34 s (it reads the 0.2 floor as 0.30 -
//             0.34 for a while); 0.2 -> 1.0 above 0.5 after 0.16 .. 0.18 s
// The bounds are the claims' own targets (README): speed 1.58 .. 1.73 (the measured spread with
// 0.07 on each side), the body within 1.5 cm of the CoM command (-0.10 m: at least 7 cm down),
// slip at least 15 % lower at the speed kept, settling within 1.5 s in at least 4 of 5 seeds per
// direction and within 2.5 s in every one (measure_targets.py, seeds 1 - 10: 9 and 10 of 10).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "quadfx/sim/controllers.hpp"
#include "quadfx/sim/run.hpp"

namespace quadfx::sim {
namespace {

RunConfig claim_run(const std::string& controller, float vx, float freq_hz, std::uint64_t seed, double seconds) {
  RunConfig c;
  c.controller = controller;
  c.commands.gait = fw::Gait::Trot;
  c.commands.vx_mps = vx;
  c.commands.freq_hz = freq_hz;
  c.world.seed = seed;
  c.world.randomisation.motor_strength_min = 0.9f;
  c.world.randomisation.motor_strength_max = 1.1f;
  c.seconds = seconds;
  c.stop_on_fall = false;
  c.record = false;
  return c;
}

// Slip over every stance of several seeds (as quadfx-sim run --seeds pools it).
struct Pooled {
  double slip_cm = 0.0, speed_mps = 0.0, com_offset_m = 0.0;
  int falls = 0;
};
Pooled pooled(const std::string& controller, float vx, float freq_hz, float mu, std::uint64_t first_seed, int seeds) {
  std::vector<Summary> runs;
  for (int k = 0; k < seeds; ++k) {
    RunConfig c = claim_run(controller, vx, freq_hz, first_seed + static_cast<std::uint64_t>(k), 12.0);
    c.world.combine = CombineMode::Multiply;
    c.world.mu = mu;
    runs.push_back(run_episode(c).summary);
  }
  const Summary s = pool_summaries(runs.data(), static_cast<int>(runs.size())).pooled;
  return {s.slip_cm_mean, s.speed_mps, s.com_height_change_m, s.falls};
}

// Time after `t_switch` from which the friction estimate stays settled: within 0.1 of a low
// floor (<= 0.3), at least 0.5 on a high one; the run's remaining time when it never does.
double settle_time_s(const RunResult& r, double t_switch, float mu_after) {
  double last_unsettled = t_switch;
  for (const TimeRecord& t : r.series) {
    if (t.t_s <= t_switch) continue;
    const bool ok = mu_after <= 0.3f ? std::fabs(t.friction_estimate - mu_after) <= 0.1f : t.friction_estimate >= 0.5f;
    if (!ok) last_unsettled = t.t_s;
  }
  return last_unsettled - t_switch;
}

TEST(SimClaims, PolicyTracksTrot1p5WithoutFalls) {
  if (!has_network_controllers()) GTEST_SKIP() << "no trained networks in this build";
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const RunResult r = run_episode(claim_run("policy", 1.5f, 3.0f, seed, 10.0));
    std::printf("policy trot 1.5 m/s seed %llu: speed %.3f m/s, falls %d\n", static_cast<unsigned long long>(seed),
                r.summary.speed_mps, r.summary.falls);
    EXPECT_EQ(r.summary.falls, 0) << "seed " << seed;
    EXPECT_GE(r.summary.speed_mps, 1.58) << "seed " << seed;
    EXPECT_LE(r.summary.speed_mps, 1.73) << "seed " << seed;
  }
}

// Mean base height over seeds 1-3 of a 10 s policy trot at 1.0 m/s on mu 1.0 with a CoM offset.
double mean_base_height(float offset_m) {
  double sum = 0.0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    RunConfig c = claim_run("policy", 1.0f, 3.0f, seed, 10.0);
    c.commands.com_height_offset_m = offset_m;
    const Summary s = run_episode(c).summary;
    EXPECT_EQ(s.falls, 0) << "offset " << offset_m << " seed " << seed;
    sum += s.base_height_mean_m;
  }
  return sum / 3.0;
}

TEST(SimClaims, PolicyBodyFollowsTheCoMCommand) {
  if (!has_network_controllers()) GTEST_SKIP() << "no trained networks in this build";
  const double nominal = mean_base_height(0.0f);
  for (const float offset : {-0.10f, -0.06f, 0.03f}) {
    const double moved = mean_base_height(offset) - nominal;
    std::printf("policy trot 1.0 m/s, CoM offset %+.2f m: the base moves %+.4f m\n", static_cast<double>(offset), moved);
    if (offset < -0.08f) {
      EXPECT_LE(moved, -0.07) << "a -0.10 m command must lower the body by at least 7 cm";
    } else {
      EXPECT_NEAR(moved, offset, 0.015) << "offset " << offset;
    }
  }
}

TEST(SimClaims, AdaptiveSlipsLessThanFixedHeightOnMu02At0p5) {
  if (!has_network_controllers()) GTEST_SKIP() << "no trained networks in this build";
  const Pooled adaptive = pooled("adaptive", 0.5f, 2.0f, 0.2f, 1, 10);
  const Pooled fixed = pooled("policy", 0.5f, 2.0f, 0.2f, 1, 10);
  const double ratio = adaptive.slip_cm / fixed.slip_cm;
  std::printf("mu 0.2 trot 0.5 m/s, 10 seeds x 12 s: slip adaptive %.3f cm vs fixed %.3f cm (ratio %.3f), "
              "speed %.3f / %.3f m/s, CoM offset %.4f m, falls %d / %d\n",
              adaptive.slip_cm, fixed.slip_cm, ratio, adaptive.speed_mps, fixed.speed_mps, adaptive.com_offset_m,
              adaptive.falls, fixed.falls);
  EXPECT_LE(ratio, 0.85) << "adaptive must slip at least 15% less than the fixed height";
  EXPECT_LT(adaptive.com_offset_m, -0.05) << "the decision layer lowers the CoM on mu 0.2 at 0.5 m/s";
  EXPECT_EQ(adaptive.falls, 0);
  EXPECT_EQ(fixed.falls, 0);
  EXPECT_GE(adaptive.speed_mps, 0.9 * fixed.speed_mps);  // the slip is not bought by walking slower
}

TEST(SimClaims, FrictionEstimateSettlesAfterAFloorSwitch) {
  if (!has_network_controllers()) GTEST_SKIP() << "no trained networks in this build";
  struct Case {
    float before, after;
  };
  for (const Case k : {Case{1.0f, 0.2f}, Case{0.2f, 1.0f}}) {
    int settled = 0;
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      RunConfig c = claim_run("adaptive", 1.0f, 2.5f, seed, 10.0);
      c.record = true;
      c.world.combine = CombineMode::Multiply;
      c.world.mu = k.before;
      c.world.switches.push_back({5.0, k.after});
      const RunResult r = run_episode(c);
      ASSERT_FALSE(r.series.empty());
      const double settle = settle_time_s(r, 5.0, k.after);
      std::printf("switch %.1f -> %.1f at 5 s, seed %llu: settled after %.2f s, last estimate %.3f\n",
                  static_cast<double>(k.before), static_cast<double>(k.after), static_cast<unsigned long long>(seed),
                  settle, static_cast<double>(r.series.back().friction_estimate));
      settled += settle <= 1.5 ? 1 : 0;
      EXPECT_LE(settle, 2.5) << k.before << " -> " << k.after << " seed " << seed;
      EXPECT_EQ(r.summary.falls, 0) << k.before << " -> " << k.after << " seed " << seed;
    }
    EXPECT_GE(settled, 4) << k.before << " -> " << k.after << ": settled within 1.5 s in " << settled << " of 5 seeds";
  }
}

}  // namespace
}  // namespace quadfx::sim
