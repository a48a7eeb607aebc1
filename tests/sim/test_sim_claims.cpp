// The headline claims of the shipped networks, closed loop: each test fails when its claim
// breaks. Every run goes the way quadfx-sim run goes: run_episode -> LoopBridge ->
// app::ControlLoop (the board's supervisor) -> the fixed-point generated networks.
//
// Held-out seeds. The recipe, the decision table and the targets were tuned on seeds 1 - 10
// (measure_targets.py); a claim guarded on those seeds says little about the next seed. Every
// claim here runs on seeds nothing was tuned on (kClaimSeeds: 101 - ; the slip claim, which
// pools ten seeds, on 21 - 30), and every bound is set from the spread of those measures over
// held-out seeds, with a margin, in the one block of constants below. Motor strength is drawn
// per seed in 0.9 .. 1.1 (as measure_targets.py does), so seeds differ.
//
// Re-measure the spreads (after new weights or a new decision table), then set the constants:
//   build/host/bin/test_sim_claims --gtest_also_run_disabled_tests \
//       --gtest_filter='SimClaimsSpread.*'
// It prints, per claim, the measure over kSpreadSeeds (and the slip ratio of kSpreadSlipPools)
// with its min and max.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "quadfx/sim/controllers.hpp"
#include "quadfx/sim/run.hpp"

namespace quadfx::sim {
namespace {

struct Seeds {
  std::uint64_t first;
  int count;
};

// ---- Seeds and bounds: the one place each claim's figures live.
constexpr Seeds kClaimSeeds{101, 5};     // speed, settling; the CoM claim takes the first 3
constexpr Seeds kSlipSeeds{21, 10};      // the slip claim's pool (one pooled figure)
constexpr Seeds kSpreadSeeds{101, 30};   // SimClaimsSpread: where the bounds below come from
constexpr Seeds kSpreadComSeeds{101, 15};  // the CoM claim's spread: 5 triples
constexpr Seeds kSpreadSlipPools[] = {{21, 10}, {31, 10}, {41, 10}, {51, 10}};
// Speed, policy trot 1.5 m/s 3 Hz, 10 s: every seed within [kSpeedMin, kSpeedMax] m/s.
// Held-out spread (kSpreadSeeds, 30 seeds): 1.509 .. 1.539 m/s, no falls; bound: that range
// +- 0.03 m/s, rounded out.
constexpr double kSpeedMin = 1.47, kSpeedMax = 1.57;
// CoM, policy trot 1.0 m/s 3 Hz, mu 1.0, 10 s, mean base height of 3 seeds against offset 0:
// -0.06 and +0.03 m within kComTolerance of the command, -0.10 m at least kComLowDrop down.
// Held-out spread (kSpreadComSeeds, 5 triples): -0.10 m moves the base -7.75 .. -7.81 cm, the
// worst |moved - command| of -0.06 / +0.03 m is 1.04 .. 1.10 cm, no falls; bound: the README's
// 1.5 cm (0.40 cm above the worst), and the -0.10 m drop 0.4 cm short of the smallest.
constexpr double kComTolerance = 0.015, kComLowDrop = 0.0735;
// Slip, trot on ice (multiply), 12 s, pooled adaptive / fixed-height ratio: at most
// kSlipRatioMax at 0.5 m/s 2 Hz on mu 0.1 and at 1.0 m/s 3 Hz on mu 0.05. With the position
// hold the shipped policy slips least at the nominal height on every floor of the sweep the
// estimator resolves (mu >= 0.1), so the decision table keeps it there; the claim is that the
// decision layer never makes the slip worse. A table with a row at mu 0.05 (-0.08 m at
// 1.0 m/s, reached by interpolation from the estimate of about 0.07) slipped 5.56 against
// 3.60 cm there (ratio 1.55). Held-out pools (kSpreadSlipPools): 1.000 on both floors (the
// adaptive controller runs the fixed height); bound: the worst + 0.02.
constexpr double kSlipRatioMax = 1.02;
struct SlipCase {
  float mu, vx, freq_hz;
};
constexpr SlipCase kSlipCases[] = {{0.1f, 0.5f, 2.0f}, {0.05f, 1.0f, 3.0f}};
// Settling after a floor switch at 5 s (adaptive, trot 1.0 m/s 2.5 Hz): every seed within
// kSettleMax s, per direction. Held-out spread (kSpreadSeeds, 30 seeds): 1.0 -> 0.2 in
// 0.28 .. 0.42 s, 0.2 -> 1.0 (estimate at least 0.5) in 0.14 .. 0.22 s; no falls. Bound: the
// worst + 0.5 s, rounded up (the target: 1.5 s in every seed).
constexpr double kSettleMax = 1.0;

std::uint64_t seed_at(Seeds s, int k) { return s.first + static_cast<std::uint64_t>(k); }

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

// ---- The measures (each claim's one definition; the tests and the spread share them).

Summary trot_1p5(std::uint64_t seed) { return run_episode(claim_run("policy", 1.5f, 3.0f, seed, 10.0)).summary; }

// Mean base height over `seeds` of a 10 s policy trot at 1.0 m/s on mu 1.0 with a CoM offset.
double mean_base_height(float offset_m, Seeds seeds, int* falls) {
  double sum = 0.0;
  for (int k = 0; k < seeds.count; ++k) {
    RunConfig c = claim_run("policy", 1.0f, 3.0f, seed_at(seeds, k), 10.0);
    c.commands.com_height_offset_m = offset_m;
    const Summary s = run_episode(c).summary;
    *falls += s.falls;
    sum += s.base_height_mean_m;
  }
  return sum / seeds.count;
}

struct ComMoves {
  float offset[3] = {-0.10f, -0.06f, 0.03f};
  double moved[3] = {};
  int falls = 0;
};
ComMoves com_moves(Seeds seeds) {
  ComMoves m;
  const double nominal = mean_base_height(0.0f, seeds, &m.falls);
  for (int i = 0; i < 3; ++i) m.moved[i] = mean_base_height(m.offset[i], seeds, &m.falls) - nominal;
  return m;
}

// Slip over every stance of several seeds (as quadfx-sim run --seeds pools it).
struct Pooled {
  double slip_cm = 0.0, speed_mps = 0.0, com_offset_m = 0.0;
  int falls = 0;
};
Pooled pooled(const std::string& controller, Seeds seeds, SlipCase sc) {
  std::vector<Summary> runs;
  for (int k = 0; k < seeds.count; ++k) {
    RunConfig c = claim_run(controller, sc.vx, sc.freq_hz, seed_at(seeds, k), 12.0);
    c.world.combine = CombineMode::Multiply;
    c.world.mu = sc.mu;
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

struct Switch {
  float before, after;
};
constexpr Switch kSwitches[] = {{1.0f, 0.2f}, {0.2f, 1.0f}};

// The settling time of one seed, and its falls.
double settle_after_switch(Switch k, std::uint64_t seed, int* falls) {
  RunConfig c = claim_run("adaptive", 1.0f, 2.5f, seed, 10.0);
  c.record = true;
  c.world.combine = CombineMode::Multiply;
  c.world.mu = k.before;
  c.world.switches.push_back({5.0, k.after});
  const RunResult r = run_episode(c);
  *falls += r.summary.falls;
  return r.series.empty() ? 1e9 : settle_time_s(r, 5.0, k.after);
}

// ---- The claims, on held-out seeds.

TEST(SimClaims, PolicyTracksTrot1p5WithoutFalls) {
  if (!has_network_controllers()) GTEST_SKIP() << "no trained networks in this build";
  for (int k = 0; k < kClaimSeeds.count; ++k) {
    const std::uint64_t seed = seed_at(kClaimSeeds, k);
    const Summary s = trot_1p5(seed);
    std::printf("policy trot 1.5 m/s seed %llu: speed %.3f m/s, falls %d\n", static_cast<unsigned long long>(seed),
                s.speed_mps, s.falls);
    EXPECT_EQ(s.falls, 0) << "seed " << seed;
    EXPECT_GE(s.speed_mps, kSpeedMin) << "seed " << seed;
    EXPECT_LE(s.speed_mps, kSpeedMax) << "seed " << seed;
  }
}

TEST(SimClaims, PolicyBodyFollowsTheCoMCommand) {
  if (!has_network_controllers()) GTEST_SKIP() << "no trained networks in this build";
  const ComMoves m = com_moves({kClaimSeeds.first, 3});
  EXPECT_EQ(m.falls, 0);
  for (int i = 0; i < 3; ++i) {
    std::printf("policy trot 1.0 m/s, CoM offset %+.2f m: the base moves %+.4f m\n", static_cast<double>(m.offset[i]),
                m.moved[i]);
    if (m.offset[i] < -0.08f) {
      EXPECT_LE(m.moved[i], -kComLowDrop) << "a -0.10 m command must lower the body by at least " << kComLowDrop << " m";
    } else {
      EXPECT_NEAR(m.moved[i], m.offset[i], kComTolerance) << "offset " << m.offset[i];
    }
  }
}

TEST(SimClaims, AdaptiveSlipsNoMoreThanFixedHeightOnIce) {
  if (!has_network_controllers()) GTEST_SKIP() << "no trained networks in this build";
  for (const SlipCase sc : kSlipCases) {
    const Pooled adaptive = pooled("adaptive", kSlipSeeds, sc);
    const Pooled fixed = pooled("policy", kSlipSeeds, sc);
    const double ratio = adaptive.slip_cm / fixed.slip_cm;
    std::printf("mu %.2f trot %.1f m/s, seeds %llu - %llu x 12 s: slip adaptive %.3f cm vs fixed %.3f cm (ratio %.3f), "
                "speed %.3f / %.3f m/s, CoM offset %.4f m, falls %d / %d\n",
                static_cast<double>(sc.mu), static_cast<double>(sc.vx),
                static_cast<unsigned long long>(kSlipSeeds.first),
                static_cast<unsigned long long>(seed_at(kSlipSeeds, kSlipSeeds.count - 1)), adaptive.slip_cm,
                fixed.slip_cm, ratio, adaptive.speed_mps, fixed.speed_mps, adaptive.com_offset_m, adaptive.falls,
                fixed.falls);
    EXPECT_LE(ratio, kSlipRatioMax) << "adaptive / fixed-height slip, mu " << sc.mu;
    EXPECT_EQ(adaptive.falls, 0);
    EXPECT_EQ(fixed.falls, 0);
    EXPECT_GE(adaptive.speed_mps, 0.9 * fixed.speed_mps);  // not bought by walking slower
  }
}

TEST(SimClaims, FrictionEstimateSettlesAfterAFloorSwitch) {
  if (!has_network_controllers()) GTEST_SKIP() << "no trained networks in this build";
  for (const Switch k : kSwitches) {
    int falls = 0;
    for (int i = 0; i < kClaimSeeds.count; ++i) {
      const std::uint64_t seed = seed_at(kClaimSeeds, i);
      const double settle = settle_after_switch(k, seed, &falls);
      std::printf("switch %.1f -> %.1f at 5 s, seed %llu: settled after %.2f s\n", static_cast<double>(k.before),
                  static_cast<double>(k.after), static_cast<unsigned long long>(seed), settle);
      EXPECT_LE(settle, kSettleMax) << k.before << " -> " << k.after << " seed " << seed;
    }
    EXPECT_EQ(falls, 0) << k.before << " -> " << k.after;
  }
}

// ---- The held-out spreads behind the bounds (not run in CI: the command at the top).

void print_range(const char* what, const std::vector<double>& v) {
  std::printf("%s: min %.4f max %.4f over %zu\n", what, *std::min_element(v.begin(), v.end()),
              *std::max_element(v.begin(), v.end()), v.size());
}

TEST(SimClaimsSpread, DISABLED_HeldOutSpread) {
  if (!has_network_controllers()) GTEST_SKIP() << "no trained networks in this build";
  std::vector<double> speed;
  int falls = 0;
  for (int k = 0; k < kSpreadSeeds.count; ++k) {
    const Summary s = trot_1p5(seed_at(kSpreadSeeds, k));
    speed.push_back(s.speed_mps);
    falls += s.falls;
  }
  print_range("speed, policy trot 1.5 m/s, m/s", speed);
  std::printf("  falls %d\n", falls);
  // The CoM claim averages 3 seeds: its spread over consecutive triples.
  std::vector<double> com_low, com_dev;
  for (int k = 0; k + 3 <= kSpreadComSeeds.count; k += 3) {
    const ComMoves m = com_moves({seed_at(kSpreadComSeeds, k), 3});
    com_low.push_back(m.moved[0]);
    com_dev.push_back(std::max(std::fabs(m.moved[1] - m.offset[1]), std::fabs(m.moved[2] - m.offset[2])));
    falls += m.falls;
  }
  print_range("CoM -0.10 m command: base moved, m (per 3 seeds)", com_low);
  print_range("CoM -0.06 / +0.03 m: worst |moved - command|, m (per 3 seeds)", com_dev);
  std::vector<double> ratio;
  for (const Seeds pool : kSpreadSlipPools) {
    for (const SlipCase sc : kSlipCases) {
      const Pooled a = pooled("adaptive", pool, sc), f = pooled("policy", pool, sc);
      ratio.push_back(a.slip_cm / f.slip_cm);
      std::printf("  slip mu %.2f %.1f m/s, seeds %llu +%d: adaptive %.3f cm, fixed %.3f cm, ratio %.3f, CoM %.4f m, "
                  "speed %.3f / %.3f, falls %d / %d\n",
                  static_cast<double>(sc.mu), static_cast<double>(sc.vx), static_cast<unsigned long long>(pool.first),
                  pool.count, a.slip_cm, f.slip_cm, a.slip_cm / f.slip_cm, a.com_offset_m, a.speed_mps, f.speed_mps,
                  a.falls, f.falls);
    }
  }
  print_range("slip ratio adaptive / fixed (per pool of 10 seeds and floor)", ratio);
  for (const Switch k : kSwitches) {
    std::vector<double> settle;
    int switch_falls = 0;
    for (int i = 0; i < kSpreadSeeds.count; ++i) settle.push_back(settle_after_switch(k, seed_at(kSpreadSeeds, i), &switch_falls));
    std::sort(settle.begin(), settle.end());
    std::printf("settling %.1f -> %.1f, s: sorted", static_cast<double>(k.before), static_cast<double>(k.after));
    for (double s : settle) std::printf(" %.2f", s);
    std::printf("; falls %d\n", switch_falls);
  }
}

}  // namespace
}  // namespace quadfx::sim
