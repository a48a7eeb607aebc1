// Metrics on synthetic trajectories with known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "quadfx/sim/metrics.hpp"

namespace quadfx::sim {
namespace {

constexpr double kDt = 0.005;

MetricSample standing_sample(double t) {
  MetricSample s;
  s.t_s = t;
  s.dt_s = kDt;
  s.base_height_m = 0.3f;
  return s;
}

// Feeds `n` samples from t0 with foot 0 in contact (force 50 N) sliding at (vx, vy).
double feed_stance(MetricsAccumulator& m, double t0, int n, float vx, float vy) {
  double t = t0;
  for (int k = 0; k < n; ++k, t += kDt) {
    MetricSample s = standing_sample(t);
    s.foot_normal_force_n[0] = 50.0f;
    s.foot_contact_vel_xy_mps[0] = {vx, vy};
    m.add(s);
  }
  return t;
}

double feed_air(MetricsAccumulator& m, double t0, int n) {
  double t = t0;
  for (int k = 0; k < n; ++k, t += kDt) m.add(standing_sample(t));
  return t;
}

MetricsConfig no_skip() {
  MetricsConfig c;
  c.skip_s = 0.0;
  return c;
}

TEST(Metrics, FootSlidingOneCentimetreInOneStance) {
  MetricsAccumulator m(no_skip());
  double t = feed_air(m, 0.0, 10);
  // 50 samples x 5 ms = 0.25 s at 4 cm/s = 1 cm, diagonal direction.
  t = feed_stance(m, t, 50, 0.04f * 0.6f, 0.04f * 0.8f);
  feed_air(m, t, 10);
  const Summary s = m.summary();
  EXPECT_EQ(s.stances, 1u);
  EXPECT_NEAR(s.slip_cm_mean, 1.0, 1e-5);
  EXPECT_NEAR(s.slip_cm_std, 0.0, 1e-9);
  EXPECT_NEAR(s.slip_path_cm_mean, 1.0, 1e-5);
}

TEST(Metrics, NetSlideIgnoresBackAndForthButPathDoesNot) {
  MetricsAccumulator m(no_skip());
  double t = feed_stance(m, 0.0, 25, 0.04f, 0.0f);
  t = feed_stance(m, t, 25, -0.04f, 0.0f);
  feed_air(m, t, 5);
  const Summary s = m.summary();
  EXPECT_EQ(s.stances, 1u);
  EXPECT_NEAR(s.slip_cm_mean, 0.0, 1e-5);
  EXPECT_NEAR(s.slip_path_cm_mean, 1.0, 1e-5);
}

TEST(Metrics, MeanAndStdOverStances) {
  MetricsAccumulator m(no_skip());
  double t = feed_stance(m, 0.0, 50, 0.04f, 0.0f);  // 1 cm
  t = feed_air(m, t, 20);
  t = feed_stance(m, t, 50, 0.12f, 0.0f);  // 3 cm
  feed_air(m, t, 20);
  const Summary s = m.summary();
  EXPECT_EQ(s.stances, 2u);
  EXPECT_NEAR(s.slip_cm_mean, 2.0, 1e-5);
  EXPECT_NEAR(s.slip_cm_std, 1.0, 1e-5);  // population std of {1, 3}
}

TEST(Metrics, StanceOpenAtTheEndOrBeforeTheWindowIsNotCounted) {
  MetricsConfig c;
  c.skip_s = 1.0;
  MetricsAccumulator m(c);
  double t = feed_stance(m, 0.0, 50, 0.04f, 0.0f);  // starts before the window
  t = feed_air(m, t, 200);
  t = feed_stance(m, t, 50, 0.08f, 0.0f);  // inside: 2 cm
  t = feed_air(m, t, 10);
  feed_stance(m, t, 50, 0.2f, 0.0f);  // still open at the end
  const Summary s = m.summary();
  EXPECT_EQ(s.stances, 1u);
  EXPECT_NEAR(s.slip_cm_mean, 2.0, 1e-5);
}

TEST(Metrics, ContactBelowOneNewtonIsAir) {
  MetricsAccumulator m(no_skip());
  double t = 0.0;
  for (int k = 0; k < 50; ++k, t += kDt) {
    MetricSample s = standing_sample(t);
    s.foot_normal_force_n[0] = 0.9f;
    s.foot_contact_vel_xy_mps[0] = {1.0f, 0.0f};
    m.add(s);
  }
  feed_air(m, t, 5);
  EXPECT_EQ(m.summary().stances, 0u);
}

TEST(Metrics, SpeedSkipsTheFirstTwoSeconds) {
  MetricsAccumulator m;  // skip 2 s
  for (int k = 0; k < 800; ++k) {
    MetricSample s = standing_sample(k * kDt);
    s.vx_mps = s.t_s < 2.0 ? 0.0f : 0.5f;
    s.vx_cmd_mps = 0.5f;
    s.vy_mps = 0.1f;
    s.wz_rad_s = -0.2f;
    s.wz_cmd_rad_s = 0.1f;
    s.com_height_offset_m = -0.05f;
    m.add(s);
  }
  const Summary s = m.summary();
  EXPECT_NEAR(s.speed_mps, 0.5, 1e-6);
  EXPECT_NEAR(s.vx_error_rms_mps, 0.0, 1e-6);
  EXPECT_NEAR(s.vy_error_rms_mps, 0.1, 1e-6);
  EXPECT_NEAR(s.yaw_rate_error_rms_rad_s, 0.3, 1e-6);
  EXPECT_NEAR(s.com_height_change_m, -0.05, 1e-6);
  EXPECT_NEAR(s.evaluated_s, (799 - 400) * kDt, 1e-9);  // samples with t > 2 s
}

TEST(Metrics, FrictionEstimateOverTheWindow) {
  MetricsAccumulator m;  // skip 2 s
  for (int k = 0; k < 800; ++k) {
    MetricSample s = standing_sample(k * kDt);
    // 0.9 while skipped; in the window a ramp from 0.2 (k = 401) to 0.598 (k = 799).
    s.friction_estimate = k <= 400 ? 0.9f : 0.2f + 0.001f * static_cast<float>(k - 401);
    m.add(s);
  }
  const Summary s = m.summary();
  EXPECT_NEAR(s.friction_estimate_mean, (0.2 + 0.598) / 2.0, 1e-5);
  EXPECT_NEAR(s.friction_estimate_last, 0.598, 1e-6);

  // Pooled over runs: the mean of the runs, weighted by their evaluated time.
  Summary other = s;
  other.friction_estimate_mean = 1.0;
  other.friction_estimate_last = 2.0;
  other.evaluated_s = 3.0 * s.evaluated_s;
  const Summary runs[2] = {s, other};
  const PooledSummary p = pool_summaries(runs, 2);
  EXPECT_NEAR(p.pooled.friction_estimate_mean, (s.friction_estimate_mean + 3.0) / 4.0, 1e-9);
  EXPECT_NEAR(p.pooled.friction_estimate_last, (s.friction_estimate_last + 6.0) / 4.0, 1e-9);
}

TEST(Metrics, ShortRunFallsBackToEverySample) {
  MetricsAccumulator m;  // skip 2 s, run only 1 s
  for (int k = 0; k < 200; ++k) {
    MetricSample s = standing_sample(k * kDt);
    s.vx_mps = 0.25f;
    m.add(s);
  }
  EXPECT_NEAR(m.summary().speed_mps, 0.25, 1e-6);
  EXPECT_NEAR(m.summary().evaluated_s, 1.0, 1e-9);
}

TEST(Metrics, ContactAgreementCountsTimeFootPairs) {
  MetricsAccumulator m(no_skip());
  for (int k = 0; k < 100; ++k) {
    MetricSample s = standing_sample(k * kDt);
    s.desired_contact = {1.0f, 0.6f, 0.4f, 0.0f};
    // Foot 0 agrees always, foot 1 half the time, foot 2 never (desired air, measured contact),
    // foot 3 always (air, air).
    s.foot_normal_force_n = {100.0f, k % 2 ? 100.0f : 0.0f, 20.0f, 0.0f};
    m.add(s);
  }
  EXPECT_NEAR(m.summary().contact_agreement, (100 + 50 + 0 + 100) / 400.0, 1e-9);
}

TEST(Metrics, FallsCountEntriesIntoTheFallenState) {
  MetricsAccumulator m(no_skip());
  for (int k = 0; k < 300; ++k) {
    MetricSample s = standing_sample(k * kDt);
    if (k >= 100 && k < 150) s.base_height_m = 0.05f;  // first fall at k = 100
    if (k >= 200 && k < 210) s.roll_rad = 1.2f;        // second: tipped over
    if (k >= 250) s.pitch_rad = -0.9f;                 // within 1 rad: not a fall
    m.add(s);
  }
  const Summary s = m.summary();
  EXPECT_EQ(s.falls, 2);
  EXPECT_NEAR(s.first_fall_s, 100 * kDt, 1e-9);
  EXPECT_FALSE(m.fallen());
}

TEST(Metrics, RunningStatMergeEqualsOnePass) {
  RunningStat a, b, all;
  for (int i = 0; i < 10; ++i) {
    const double x = i * i * 0.5 - 3.0;
    (i < 4 ? a : b).add(x);
    all.add(x);
  }
  a.merge(b);
  EXPECT_EQ(a.count(), all.count());
  EXPECT_NEAR(a.mean(), all.mean(), 1e-12);
  EXPECT_NEAR(a.stddev(), all.stddev(), 1e-12);
}

TEST(Metrics, PoolingSeedsEqualsOneAccumulatorOverAllStances) {
  // Two runs: stances of 1 and 3 cm in the first, 2 cm in the second.
  MetricsAccumulator a(no_skip()), b(no_skip()), all(no_skip());
  double t = feed_stance(a, 0.0, 50, 0.04f, 0.0f);
  t = feed_air(a, t, 10);
  t = feed_stance(a, t, 50, 0.12f, 0.0f);
  feed_air(a, t, 10);
  t = feed_stance(b, 0.0, 50, 0.08f, 0.0f);
  feed_air(b, t, 10);
  Summary runs[2] = {a.summary(), b.summary()};
  runs[0].speed_mps = 0.4;
  runs[1].speed_mps = 0.6;
  runs[1].falls = 1;
  runs[1].first_fall_s = 3.0;
  const PooledSummary p = pool_summaries(runs, 2);
  EXPECT_EQ(p.runs, 2);
  EXPECT_EQ(p.pooled.stances, 3u);
  EXPECT_NEAR(p.pooled.slip_cm_mean, 2.0, 1e-5);
  EXPECT_NEAR(p.pooled.slip_cm_std, std::sqrt(2.0 / 3.0), 1e-5);  // population std of {1, 3, 2}
  EXPECT_EQ(p.pooled.falls, 1);
  EXPECT_DOUBLE_EQ(p.pooled.first_fall_s, 3.0);
  // Speeds weighted by evaluated time (0.6 s and 0.3 s).
  EXPECT_NEAR(p.pooled.speed_mps, (0.4 * runs[0].evaluated_s + 0.6 * runs[1].evaluated_s) /
                                      (runs[0].evaluated_s + runs[1].evaluated_s), 1e-9);
  EXPECT_NEAR(p.speed_std_over_runs_mps, 0.1, 1e-9);
}


// World-frame progress and heading: a robot commanded straight ahead at 1 m/s that instead
// walks at 1 m/s along a heading that turns at 0.1 rad/s for 10 s.
TEST(Metrics, ProgressAndHeadingDriftOfATurningRobot) {
  MetricsAccumulator m(no_skip());
  const double w = 0.1;
  const int n = 2000;  // 10 s
  for (int k = 1; k <= n; ++k) {
    const double t = k * kDt;
    MetricSample s = standing_sample(t);
    s.vx_cmd_mps = 1.0f;
    const double yaw = 0.3 + w * t;  // starts at 0.3 rad: the commanded path starts there too
    s.yaw_rad = static_cast<float>(std::remainder(yaw, 2.0 * 3.14159265358979323846));
    s.vel_world_xy_mps = {static_cast<float>(std::cos(yaw)), static_cast<float>(std::sin(yaw))};
    s.wz_rad_s = static_cast<float>(w);
    m.add(s);
  }
  const Summary s = m.summary();
  // Path along yaw0 + w t against the commanded yaw0 (the first sample's heading): over the
  // n samples, progress = sin(w T) / w and lateral = (1 - cos(w T)) / w with T = n dt (a
  // Riemann sum: within dt of it); the heading turned by w (n - 1) dt after the first sample.
  const double T = n * kDt;
  EXPECT_NEAR(s.commanded_distance_m, T, 1e-6);
  EXPECT_NEAR(s.progress_m, std::sin(w * T) / w, 3e-3);
  EXPECT_NEAR(s.lateral_drift_m, (1.0 - std::cos(w * T)) / w, 3e-3);
  EXPECT_NEAR(s.progress_pct, 100.0 * s.progress_m / s.commanded_distance_m, 1e-9);
  EXPECT_NEAR(s.heading_drift_deg, w * (n - 1) * kDt * 180.0 / 3.14159265358979323846, 0.01);
  EXPECT_NEAR(s.heading_drift_abs_deg, s.heading_drift_deg, 1e-12);
  EXPECT_NEAR(s.yaw_rate_mean_rad_s, w * (n - 1) / n, 1e-6);  // the yaw turned over T minus one step
}

// The commanded path is the run's first heading, not the heading when the window opens: a
// robot that turns by 0.1 rad during the skipped 2 s and walks on along the new heading has
// drifted by that turn and walks off the path; one that turns back before the window has not.
TEST(Metrics, PathFrameIsTheRunsFirstHeadingNotTheWindowsFirst) {
  MetricsConfig c;
  c.skip_s = 2.0;
  auto run = [&](bool turn_back) {
    MetricsAccumulator m(c);
    for (int k = 1; k <= 2000; ++k) {  // 10 s
      const double t = k * kDt;
      MetricSample s = standing_sample(t);
      s.vx_cmd_mps = 1.0f;
      const double u = t - kDt;                      // the first sample at heading 0
      const double ramp = std::min(u, 1.0) * 0.1;  // 0 -> 0.1 rad over the first second
      const double yaw = turn_back && u > 1.0 ? std::max(0.0, 0.1 - (u - 1.0) * 0.2) : ramp;  // back by 1.5 s
      s.yaw_rad = static_cast<float>(yaw);
      s.vel_world_xy_mps = {static_cast<float>(std::cos(yaw)), static_cast<float>(std::sin(yaw))};
      m.add(s);
    }
    return m.summary();
  };
  const Summary kept = run(false);
  EXPECT_NEAR(kept.heading_drift_deg, 0.1 * 180.0 / 3.14159265358979323846, 1e-3);
  EXPECT_NEAR(kept.lateral_drift_m, 8.0 * std::sin(0.1), 1e-3);  // the 8 s window along 0.1 rad
  EXPECT_NEAR(kept.progress_m, 8.0 * std::cos(0.1), 1e-3);
  EXPECT_NEAR(kept.yaw_rate_mean_rad_s, 0.0, 1e-9);  // the window's own yaw rate: it did not turn there
  const Summary back = run(true);
  EXPECT_NEAR(back.heading_drift_deg, 0.0, 1e-6);
  EXPECT_NEAR(back.lateral_drift_m, 0.0, 1e-6);
  EXPECT_NEAR(back.progress_m, 8.0, 1e-3);
  EXPECT_NEAR(back.yaw_rate_mean_rad_s, 0.0, 1e-9);
}

// A commanded turn is not drift: yaw rate 0.5 commanded and done, across the +-pi wrap.
TEST(Metrics, CommandedTurnIsNotHeadingDrift) {
  MetricsAccumulator m(no_skip());
  for (int k = 1; k <= 4000; ++k) {  // 20 s at 0.5 rad/s: 10 rad, wraps round more than once
    const double t = k * kDt;
    MetricSample s = standing_sample(t);
    s.wz_cmd_rad_s = 0.5f;
    s.yaw_rad = static_cast<float>(std::remainder(0.5 * t, 2.0 * 3.14159265358979323846));
    m.add(s);
  }
  EXPECT_NEAR(m.summary().heading_drift_deg, 0.0, 0.05);
  EXPECT_EQ(m.summary().commanded_distance_m, 0.0);
  EXPECT_EQ(m.summary().progress_pct, 0.0);
}

TEST(Metrics, BaseHeightAgainstTheCommandedHeight) {
  MetricsConfig c = no_skip();
  c.nominal_base_height_m = 0.30f;
  MetricsAccumulator m(c);
  for (int k = 1; k <= 100; ++k) {
    MetricSample s = standing_sample(k * kDt);  // base at 0.3 m
    s.com_height_offset_m = -0.05f;             // asked for 0.25 m
    m.add(s);
  }
  EXPECT_NEAR(m.summary().base_height_commanded_m, 0.25, 1e-6);
  EXPECT_NEAR(m.summary().base_height_error_m, 0.05, 1e-6);
}

TEST(Metrics, PooledDriftIsTheMeanOfMagnitudesWithTheWorstBeside) {
  Summary a, b;
  a.evaluated_s = b.evaluated_s = 10.0;
  a.heading_drift_deg = 4.0;
  a.heading_drift_abs_deg = 4.0;
  b.heading_drift_deg = -8.0;
  b.heading_drift_abs_deg = 8.0;
  a.progress_pct = 90.0;
  b.progress_pct = 70.0;
  const Summary runs[] = {a, b};
  const PooledSummary p = pool_summaries(runs, 2);
  EXPECT_NEAR(p.pooled.heading_drift_abs_deg, 6.0, 1e-12);
  EXPECT_NEAR(p.pooled.heading_drift_deg, -2.0, 1e-12);
  EXPECT_NEAR(p.heading_drift_abs_max_deg, 8.0, 1e-12);
  EXPECT_NEAR(p.progress_pct_min, 70.0, 1e-12);
}

}  // namespace
}  // namespace quadfx::sim

namespace quadfx::sim {
namespace {

// The feet with a finite `offsets_s[i]` on a 4 Hz schedule (stance the first half of each
// `period`), landing that offset after each scheduled touchdown (negative: early) and lifting
// off as late; the others stand. The run starts at phase 0.96, where an early foot is already
// down: the first scheduled touchdown the accumulator sees has no measured one of its own.
Summary periodic_touchdowns(const std::array<double, fw::kNumLegs>& offsets_s, double period = 0.25,
                            bool scuff = false) {
  MetricsAccumulator m(no_skip());
  for (int k = 0; k < 4000; ++k) {
    const double t = k * kDt + 0.24;  // phase 0.96 at the start
    const double phase = std::fmod(t, period) / period;
    MetricSample s = standing_sample(t);
    for (std::size_t i = 0; i < offsets_s.size(); ++i) {
      if (!std::isfinite(offsets_s[i])) continue;
      const double foot_phase = std::fmod(t - offsets_s[i] + 10.0 * period, period) / period;
      s.desired_contact[i] = phase < 0.5 ? 1.0f : 0.0f;
      s.foot_normal_force_n[i] = foot_phase < 0.5 ? 50.0f : 0.0f;
      // A scuff: the swing foot touches the ground for 25 ms after 25 ms in the air.
      if (scuff && foot_phase >= 0.5 + 0.025 / period && foot_phase < 0.5 + 0.05 / period) s.foot_normal_force_n[i] = 20.0f;
    }
    m.add(s);
  }
  return m.summary();
}

// Foot 0 alone on the schedule.
Summary periodic_touchdowns(double offset_s, double period = 0.25, bool scuff = false) {
  const double stand = std::numeric_limits<double>::quiet_NaN();
  return periodic_touchdowns({offset_s, stand, stand, stand}, period, scuff);
}

TEST(Metrics, TouchdownLagPairsTheNearestScheduledTouchdown) {
  const Summary early = periodic_touchdowns(-0.015), late = periodic_touchdowns(0.020),
                on_time = periodic_touchdowns(0.0);
  EXPECT_NEAR(early.touchdown_lag_mean_ms, -15.0, 0.6);  // not 235 ms after the previous one
  EXPECT_LE(early.touchdown_lag_p95_ms, -13.0);
  EXPECT_NEAR(early.touchdown_lag_abs_p95_ms, 16.0, 1.01);  // |lag| 15 ms: the bin's upper edge
  EXPECT_NEAR(late.touchdown_lag_abs_p95_ms, 21.0, 1.01);
  EXPECT_NEAR(late.touchdown_lag_mean_ms, 20.0, 0.6);
  EXPECT_NEAR(on_time.touchdown_lag_mean_ms, 0.0, 0.6);
  EXPECT_GE(early.touchdowns, 75u);  // 20 s at 4 Hz, every touchdown paired
  EXPECT_GE(late.touchdowns, 75u);
  // 2 Hz with a scuff 25 ms into every swing: the scuff is 200 ms before the next stance,
  // nearer the next scheduled touchdown than the last, but no touchdown of it.
  const Summary scuffed = periodic_touchdowns(0.0, 0.5, true);
  EXPECT_NEAR(scuffed.touchdown_lag_mean_ms, 0.0, 0.6);
  EXPECT_LE(scuffed.touchdown_lag_abs_p95_ms, 1.0);
  EXPECT_GE(scuffed.touchdowns, 37u);
  EXPECT_EQ(early.touchdowns_foot[0], early.touchdowns);
  EXPECT_EQ(early.touchdowns_foot[1], 0u);
  EXPECT_NEAR(early.touchdown_lag_worst_foot_ms(), -15.0, 0.6);
}

TEST(Metrics, TouchdownLagPerFootShowsPairsThatCancel) {
  // Front feet 25 ms early, rear feet 25 ms late (a trot's pairs, as the shipped policy lands
  // them at 3 Hz): the mean over all four is 0, the feet are not. A touchdown is seen at the
  // first 5 ms sample after it, so a foot's mean may sit up to one sample off: 1.5 ms allowed.
  constexpr double kTol = 1.5;
  const Summary s = periodic_touchdowns({-0.025, -0.025, 0.025, 0.025});
  EXPECT_NEAR(s.touchdown_lag_mean_ms, 0.0, kTol);
  for (std::size_t f = 0; f < 4; ++f) {
    EXPECT_GE(s.touchdowns_foot[f], 75u);
    EXPECT_NEAR(s.touchdown_lag_foot_mean_ms[f], f < 2 ? -25.0 : 25.0, kTol) << kFootNames[f];
  }
  EXPECT_NEAR(std::fabs(s.touchdown_lag_worst_foot_ms()), 25.0, kTol);
  // Pooled over runs, each foot's mean is over the touchdowns of that foot in every run.
  const double stand = std::numeric_limits<double>::quiet_NaN();
  const Summary runs[] = {s, periodic_touchdowns({-0.005, stand, stand, 0.015})};
  const PooledSummary p = pool_summaries(runs, 2);
  EXPECT_EQ(p.pooled.touchdowns_foot[0], s.touchdowns_foot[0] + runs[1].touchdowns_foot[0]);
  EXPECT_EQ(p.pooled.touchdowns_foot[1], s.touchdowns_foot[1]);
  const double fl = (s.touchdowns_foot[0] * -25.0 + runs[1].touchdowns_foot[0] * -5.0) /
                    static_cast<double>(s.touchdowns_foot[0] + runs[1].touchdowns_foot[0]);
  EXPECT_NEAR(p.pooled.touchdown_lag_foot_mean_ms[0], fl, kTol);
  EXPECT_NEAR(p.pooled.touchdown_lag_foot_mean_ms[1], -25.0, kTol);
  EXPECT_NEAR(std::fabs(p.pooled.touchdown_lag_worst_foot_ms()), 25.0, kTol);  // FR, and RL in the one run it has
}

// A trunk that rocks: roll 0.4 rad sin(2 pi 2 t) after the skipped first second (and a large
// roll inside it, which must not count), pitch a constant 0.05 rad. RMS 0.4 / sqrt 2 =
// 16.2 deg, at most 22.9 deg; pooled with a still run of the same length the RMS is the root of
// the mean square, the largest the rocking run's.
TEST(Metrics, BodyAttitudeShowsARockingTrunk) {
  MetricsConfig cfg;
  cfg.skip_s = 1.0;
  MetricsAccumulator m(cfg);
  for (int k = 0; k < 1000; ++k) {  // 5 s
    MetricSample s = standing_sample(k * kDt);
    s.roll_rad = s.t_s <= 1.0 ? 0.6f : static_cast<float>(0.4 * std::sin(2.0 * 3.141592653589793 * 2.0 * s.t_s));
    s.pitch_rad = 0.05f;
    m.add(s);
  }
  const Summary rocking = m.summary();
  constexpr double kDeg = 57.29577951308232;
  EXPECT_NEAR(rocking.roll_rms_deg, kDeg * 0.4 / std::sqrt(2.0), 0.05);
  EXPECT_NEAR(rocking.roll_abs_max_deg, kDeg * 0.4, 0.01);
  EXPECT_NEAR(rocking.pitch_rms_deg, kDeg * 0.05, 1e-4);
  EXPECT_NEAR(rocking.pitch_abs_max_deg, kDeg * 0.05, 1e-4);

  MetricsAccumulator still_m(cfg);
  for (int k = 0; k < 1000; ++k) still_m.add(standing_sample(k * kDt));
  const Summary runs[] = {rocking, still_m.summary()};
  const PooledSummary p = pool_summaries(runs, 2);
  EXPECT_NEAR(p.pooled.roll_rms_deg, rocking.roll_rms_deg / std::sqrt(2.0), 0.05);
  EXPECT_DOUBLE_EQ(p.pooled.roll_abs_max_deg, rocking.roll_abs_max_deg);
}

}  // namespace
}  // namespace quadfx::sim
