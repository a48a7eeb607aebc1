// The headline claims of the shipped networks, closed loop: each test fails when its claim
// breaks. Every run goes the way quadfx-sim run goes: run_episode -> LoopBridge ->
// app::ControlLoop (the board's supervisor) -> the fixed-point generated networks.
//
// Motor strength is drawn per seed in 0.9 .. 1.1 (as measure_targets.py does), so seeds differ.
// Spread measured through this path (quadfx-sim run ... --motor-strength 0.9:1.1):
//   speed     policy, trot 1.5 m/s 3 Hz, 10 s, seeds 1-5: 1.586 .. 1.604 m/s, no falls
//             (20 s, seeds 1-10: 1.590 .. 1.623)
//   slip      trot 1.5 m/s 3 Hz on mu 0.25 (multiply), 12 s, 10 seeds pooled, adaptive / fixed
//             height: seeds 1-10 1.623 / 2.491 cm (ratio 0.652); with the supervisor's earlier
//             torque clamp: seeds 1-10 0.687, 11-20 0.756, 21-30 0.668; CoM offset -0.062 m
//   settling  adaptive, trot 1.0 m/s 2.5 Hz, floor switch at 5 s, seeds 1-5: 1.0 -> 0.2 within
//             0.1 after 0.46 .. 0.96 s; 0.2 -> 1.0 above 0.5 after 0.20 .. 0.56 s
// The bounds are the claims' own targets (README): speed >= 1.35 becomes 1.50 .. 1.70 here
// (the measured spread with 0.07 on each side), slip at least 10 % lower (ratio <= 0.90; the
// worst seed set measured 0.756), settling within 1.5 s (worst measured 0.96 s).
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
Pooled pooled(const std::string& controller, std::uint64_t first_seed, int seeds) {
  std::vector<Summary> runs;
  for (int k = 0; k < seeds; ++k) {
    RunConfig c = claim_run(controller, 1.5f, 3.0f, first_seed + static_cast<std::uint64_t>(k), 12.0);
    c.world.combine = CombineMode::Multiply;
    c.world.mu = 0.25f;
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
    EXPECT_GE(r.summary.speed_mps, 1.50) << "seed " << seed;
    EXPECT_LE(r.summary.speed_mps, 1.70) << "seed " << seed;
  }
}

TEST(SimClaims, AdaptiveSlipsLessThanFixedHeightOnMu025) {
  if (!has_network_controllers()) GTEST_SKIP() << "no trained networks in this build";
  const Pooled adaptive = pooled("adaptive", 1, 10);
  const Pooled fixed = pooled("policy", 1, 10);
  const double ratio = adaptive.slip_cm / fixed.slip_cm;
  std::printf("mu 0.25 trot 1.5 m/s, 10 seeds x 12 s: slip adaptive %.3f cm vs fixed %.3f cm (ratio %.3f), "
              "speed %.3f / %.3f m/s, CoM offset %.4f m, falls %d / %d\n",
              adaptive.slip_cm, fixed.slip_cm, ratio, adaptive.speed_mps, fixed.speed_mps, adaptive.com_offset_m,
              adaptive.falls, fixed.falls);
  EXPECT_LE(ratio, 0.90) << "adaptive must slip at least 10% less than the fixed height";
  EXPECT_LT(adaptive.com_offset_m, -0.03) << "the decision layer lowers the CoM on mu 0.25";
  EXPECT_EQ(adaptive.falls, 0);
  EXPECT_EQ(fixed.falls, 0);
  EXPECT_GE(adaptive.speed_mps, 1.35);  // the slip is not bought by walking slower
}

TEST(SimClaims, FrictionEstimateSettlesAfterAFloorSwitch) {
  if (!has_network_controllers()) GTEST_SKIP() << "no trained networks in this build";
  struct Case {
    float before, after;
  };
  for (const Case k : {Case{1.0f, 0.2f}, Case{0.2f, 1.0f}}) {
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
      EXPECT_LE(settle, 1.5) << k.before << " -> " << k.after << " seed " << seed;
      EXPECT_EQ(r.summary.falls, 0) << k.before << " -> " << k.after << " seed " << seed;
    }
  }
}

}  // namespace
}  // namespace quadfx::sim
