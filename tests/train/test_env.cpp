// The locomotion env: firmware observation, reward terms, friction sampling, resets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <utility>

#include "quadfx/fw/observation.hpp"
#include "quadfx/fw/policy_core.hpp"
#include "quadfx/train/locomotion_env.hpp"

namespace qt = quadfx::train;
namespace fw = quadfx::fw;
namespace sim = quadfx::sim;

namespace {

struct Rollout {
  std::vector<float> obs, cobs, rew, act;
  std::vector<std::uint8_t> done, to;
  explicit Rollout(const qt::LocomotionEnv& e)
      : obs(e.num_envs() * e.obs_dim()), cobs(e.num_envs() * e.critic_obs_dim()), rew(e.num_envs()),
        act(e.num_envs() * e.act_dim(), 0.0f), done(e.num_envs()), to(e.num_envs()) {}
};

qt::LocomotionEnvConfig small(int n, std::uint64_t seed = 3) {
  qt::LocomotionEnvConfig c;
  c.num_envs = n;
  c.threads = 2;
  c.seed = seed;
  c.curriculum = false;
  return c;
}

// The commands every env of `c` draws at reset.
std::vector<fw::Commands> commands_at_reset(const qt::LocomotionEnvConfig& c) {
  qt::LocomotionEnv env(c);
  Rollout r(env);
  env.reset_all(r.obs.data(), r.cobs.data());
  std::vector<fw::Commands> cmds;
  for (int i = 0; i < env.num_envs(); ++i) cmds.push_back(env.commands(i));
  return cmds;
}

// Every env of `env` under `cmd` on a mu 1.0 `multiply` floor.
void fix_commands(qt::LocomotionEnv& env, const fw::Commands& cmd) {
  for (int i = 0; i < env.num_envs(); ++i) {
    env.set_fixed_commands(i, cmd);
    env.set_floor(i, sim::CombineMode::Multiply, 1.0f);
  }
}

// Every env of `c` (episodes not staggered) on a mu 1.0 `multiply` floor under `cmd`, zero
// actions for `steps` policy steps from a reset: the logged value `key` over those steps
// (-1 if the log has no such item).
double logged_over_fixed_command(qt::LocomotionEnvConfig c, const fw::Commands& cmd, int steps, const char* key) {
  c.stagger_episodes = false;
  qt::LocomotionEnv env(c);
  fix_commands(env, cmd);
  Rollout r(env);
  env.reset_all(r.obs.data(), r.cobs.data());
  env.take_log();
  for (int t = 0; t < steps; ++t) env.step(r.act.data(), r.obs.data(), r.cobs.data(), r.rew.data(), r.done.data(), r.to.data());
  for (const auto& kv : env.take_log()) {
    if (kv.first == key) return kv.second;
  }
  return -1.0;
}

}  // namespace

TEST(LocomotionEnv, FrictionSampledInRangeInBothModes) {
  qt::LocomotionEnvConfig c = small(24);
  c.start_level = 2;  // mu down to 0.05
  qt::LocomotionEnv env(c);
  Rollout r(env);
  env.reset_all(r.obs.data(), r.cobs.data());
  env.step(r.act.data(), r.obs.data(), r.cobs.data(), r.rew.data(), r.done.data(), r.to.data());
  float lo = 10, hi = 0;
  for (int i = 0; i < env.num_envs(); ++i) {
    const float mu = env.effective_mu(i);
    lo = std::min(lo, mu);
    hi = std::max(hi, mu);
    EXPECT_GE(mu, 0.05f - 1e-4f);
    EXPECT_LE(mu, 1.25f + 1e-4f);
  }
  EXPECT_LT(lo, 0.5f);  // `multiply` envs reach below what `average` can
  EXPECT_EQ(qt::LocomotionEnv::ground_mu_for_effective(sim::CombineMode::Average, 0.75f), 0.5f);
  EXPECT_EQ(qt::LocomotionEnv::ground_mu_for_effective(sim::CombineMode::Multiply, 0.3f), 0.3f);
}

TEST(LocomotionEnv, ZeroResidualIsTheReferenceGaitAndWalks) {
  qt::LocomotionEnv env(small(4));
  fw::Commands cmd;
  cmd.vx_mps = 0.5f;
  cmd.freq_hz = 2.0f;
  cmd.gait = fw::Gait::Trot;
  fix_commands(env, cmd);
  Rollout r(env);
  env.reset_all(r.obs.data(), r.cobs.data());
  // The observation is the firmware's: commands sit where observation.hpp puts them, the
  // velocity shaped from rest as the firmware does (PolicyConfig::command_accel_mps2).
  const float dv = fw::PolicyConfig{}.command_accel_mps2 * fw::Rates::kPolicyDt;
  ASSERT_GT(dv, 0.0f);
  for (int i = 0; i < 4; ++i) {
    const float* o = r.obs.data() + i * fw::kPolicyObsSize;
    EXPECT_FLOAT_EQ(o[fw::PolicyObsLayout::kCommandVel], dv);
    EXPECT_FLOAT_EQ(o[fw::PolicyObsLayout::kFreq], 2.0f);
    EXPECT_NEAR(o[fw::PolicyObsLayout::kGravity + 2], -1.0f, 0.05f);
  }
  env.take_log();
  double vx = 0;
  int n = 0, falls = 0;
  for (int t = 0; t < 250; ++t) {
    env.step(r.act.data(), r.obs.data(), r.cobs.data(), r.rew.data(), r.done.data(), r.to.data());
    for (int i = 0; i < 4; ++i) {
      EXPECT_TRUE(std::isfinite(r.rew[i]));
      if (r.done[i] && !r.to[i]) ++falls;
      if (t >= 100) {
        vx += env.truth(i).base_lin_vel_yaw_mps[0];
        ++n;
      }
    }
  }
  const auto log = env.take_log();
  std::printf("reference gait through the env: vx %.3f m/s, falls %d\n", vx / n, falls);
  for (const auto& kv : log) std::printf("  %-28s %.6f\n", kv.first.c_str(), kv.second);
  EXPECT_EQ(falls, 0);
  EXPECT_GT(vx / n, 0.25);
  double touchdown = 0, tracking = 0;
  for (const auto& kv : log) {
    if (kv.first == "rew_touchdown_deviation") touchdown = kv.second;
    if (kv.first == "tracking_kernel") tracking = kv.second;
  }
  EXPECT_LT(touchdown, 0.0);  // touchdowns happen and are penalised
  EXPECT_GT(tracking, 0.5);
}

TEST(LocomotionEnv, FallsTerminateAndReset) {
  qt::LocomotionEnv env(small(2));
  Rollout r(env);
  env.reset_all(r.obs.data(), r.cobs.data());
  // Saturated random-sign actions knock the robot over within a few seconds.
  bool fell = false;
  for (int t = 0; t < 400 && !fell; ++t) {
    for (size_t k = 0; k < r.act.size(); ++k) r.act[k] = ((t / 10 + k) % 2) ? 3.0f : -3.0f;
    env.step(r.act.data(), r.obs.data(), r.cobs.data(), r.rew.data(), r.done.data(), r.to.data());
    for (int i = 0; i < 2; ++i) fell = fell || (r.done[i] && !r.to[i]);
  }
  EXPECT_TRUE(fell);
  // After the reset the robot stands again: gravity points down in the new observation.
  EXPECT_NEAR(r.obs[fw::PolicyObsLayout::kGravity + 2], -1.0f, 0.2f);
}

// The fall term (--fall-penalty): the same episodes with and without it differ in reward by
// exactly the penalty on the step each robot falls, and nowhere else.
TEST(LocomotionEnv, FallPenaltyIsPaidOnTheFallingStepOnly) {
  qt::LocomotionEnvConfig with = small(2);
  with.reward.weight[qt::kRewFall] = -5.0;
  qt::LocomotionEnv a(small(2)), b(with);
  Rollout ra(a), rb(b);
  a.reset_all(ra.obs.data(), ra.cobs.data());
  b.reset_all(rb.obs.data(), rb.cobs.data());
  int falls = 0;
  for (int t = 0; t < 400; ++t) {
    for (size_t k = 0; k < ra.act.size(); ++k) ra.act[k] = rb.act[k] = ((t / 10 + k) % 2) ? 3.0f : -3.0f;
    a.step(ra.act.data(), ra.obs.data(), ra.cobs.data(), ra.rew.data(), ra.done.data(), ra.to.data());
    b.step(rb.act.data(), rb.obs.data(), rb.cobs.data(), rb.rew.data(), rb.done.data(), rb.to.data());
    for (int i = 0; i < 2; ++i) {
      ASSERT_EQ(ra.done[i], rb.done[i]) << "step " << t;
      const bool fell = ra.done[i] && !ra.to[i];
      falls += fell;
      EXPECT_NEAR(rb.rew[i] - ra.rew[i], fell ? -5.0f : 0.0f, 1e-4f) << "step " << t << " env " << i;
    }
  }
  EXPECT_GT(falls, 0);
}

TEST(LocomotionEnv, AnchorWeightsSelectGaitsAndGrippyFloors) {
  qt::LocomotionEnvConfig c = small(4);
  c.anchor_gaits = 1u << static_cast<unsigned>(fw::Gait::Trot);
  c.anchor_mu_min = 0.5f;
  qt::LocomotionEnv env(c);
  const fw::Gait gaits[4] = {fw::Gait::Trot, fw::Gait::Trot, fw::Gait::Bound, fw::Gait::Bound};
  const float mus[4] = {1.0f, 0.2f, 1.0f, 0.2f};
  for (int i = 0; i < 4; ++i) {
    fw::Commands cmd;
    cmd.gait = gaits[i];
    env.set_fixed_commands(i, cmd);
    env.set_floor(i, sim::CombineMode::Multiply, mus[i]);
  }
  Rollout r(env);
  env.reset_all(r.obs.data(), r.cobs.data());
  float w[4];
  env.anchor_weights(w);
  EXPECT_EQ(w[0], 1.0f);  // trot on a grippy floor: held to the anchor
  EXPECT_EQ(w[1], 0.0f);  // trot on mu 0.2: free to learn
  EXPECT_EQ(w[2], 0.0f);  // other gaits: never anchored here
  EXPECT_EQ(w[3], 0.0f);
}

// The env runs the board's loop: every control period is a ControlLoop period with a
// controller step, one policy step per Rates::kDecimation periods (the learner's action at the
// network call), and the supervisor's clamps act on what the learner asks for.
TEST(LocomotionEnv, RunsTheBoardsControlLoop) {
  qt::LocomotionEnvConfig c = small(2);
  c.stagger_episodes = false;
  qt::LocomotionEnv env(c);
  Rollout r(env);
  env.reset_all(r.obs.data(), r.cobs.data());
  using SC = quadfx::link::StatusCounter;
  int steps = 0;
  for (; steps < 20; ++steps) {
    env.step(r.act.data(), r.obs.data(), r.cobs.data(), r.rew.data(), r.done.data(), r.to.data());
    ASSERT_FALSE(r.done[0] || r.done[1]) << "step " << steps;
  }
  for (int i = 0; i < 2; ++i) {
    const auto& loop = env.control_loop(i);
    EXPECT_EQ(loop.counter(SC::Periods), 4u * steps) << i;
    EXPECT_EQ(loop.counter(SC::Steps), 4u * steps) << i;
    EXPECT_EQ(loop.last_telemetry().telemetry.policy_steps, static_cast<std::uint32_t>(steps)) << i;
    EXPECT_EQ(loop.mode(), quadfx::link::SafetyMode::Run) << i;
  }
  // Saturated actions ask for more torque than the joints have: the supervisor limits it.
  for (int t = 0; t < 10; ++t) {
    for (size_t k = 0; k < r.act.size(); ++k) r.act[k] = (k % 2) ? 3.0f : -3.0f;
    env.step(r.act.data(), r.obs.data(), r.cobs.data(), r.rew.data(), r.done.data(), r.to.data());
  }
  EXPECT_GT(env.control_loop(0).counter(SC::TorqueClamps) + env.control_loop(1).counter(SC::TorqueClamps), 0u);
}

// Evaluation metrics: the simulator's (metrics.hpp), over each env's first episode.
TEST(LocomotionEnv, MetricsAreTheSimulatorsOverTheFirstEpisode) {
  qt::LocomotionEnvConfig c = small(2);
  c.stagger_episodes = false;
  qt::LocomotionEnv env(c);
  fw::Commands cmd;
  cmd.vx_mps = 0.5f;
  fix_commands(env, cmd);
  sim::MetricsConfig m;
  m.skip_s = 1.0;
  env.enable_metrics(m);
  Rollout r(env);
  env.reset_all(r.obs.data(), r.cobs.data());
  for (int t = 0; t < 150; ++t) env.step(r.act.data(), r.obs.data(), r.cobs.data(), r.rew.data(), r.done.data(), r.to.data());
  for (int i = 0; i < 2; ++i) {
    const sim::Summary s = env.metrics_summary(i);
    EXPECT_NEAR(s.evaluated_s, 2.0, 0.01) << i;  // 3 s of control periods, the first second skipped
    EXPECT_GT(s.speed_mps, 0.2) << i;
    EXPECT_GT(s.stances, 0u) << i;
    EXPECT_EQ(s.falls, 0) << i;
  }
}

// The touchdown-timing term measures what the simulator's metrics measure: the reference gait
// (zero residual) lands every foot early at 2 Hz, and the term's mean per touchdown is the
// metrics' mean lag in units of 10 ms. Both count a touchdown only after a few periods in the
// air; the metrics also drop a touchdown they cannot pair with the schedule, hence the margin.
TEST(LocomotionEnv, TouchdownTimingTermIsTheMetricsLag) {
  qt::LocomotionEnvConfig c = small(2);
  c.stagger_episodes = false;
  c.reward.weight.fill(0.0);
  c.reward.weight[qt::kRewTouchdownTiming] = -1.0;
  qt::LocomotionEnv env(c);
  fw::Commands cmd;
  cmd.vx_mps = 0.5f;
  cmd.freq_hz = 2.0f;
  fix_commands(env, cmd);
  sim::MetricsConfig m;
  m.skip_s = 0.0;
  env.enable_metrics(m);
  Rollout r(env);
  env.reset_all(r.obs.data(), r.cobs.data());
  env.take_log();
  constexpr int kSteps = 200;
  for (int t = 0; t < kSteps; ++t) env.step(r.act.data(), r.obs.data(), r.cobs.data(), r.rew.data(), r.done.data(), r.to.data());
  double term = -1.0;
  for (const auto& kv : env.take_log()) {
    if (kv.first == "rew_touchdown_timing") term = -kv.second * kSteps * 2;  // summed over steps and envs
  }
  double abs_lag_ms = 0.0, touchdowns = 0.0;
  for (int i = 0; i < 2; ++i) {
    const sim::Summary s = env.metrics_summary(i);
    for (size_t f = 0; f < 4; ++f) {
      abs_lag_ms += static_cast<double>(s.touchdowns_foot[f]) * std::fabs(s.touchdown_lag_foot_mean_ms[f]);
      touchdowns += static_cast<double>(s.touchdowns_foot[f]);
      EXPECT_LT(s.touchdown_lag_foot_mean_ms[f], -5.0) << i << " " << f;  // early, every foot
    }
  }
  ASSERT_GT(touchdowns, 50.0);
  const double term_ms = 10.0 * term / touchdowns, metrics_ms = abs_lag_ms / touchdowns;
  std::printf("reference gait, trot 2 Hz: touchdown-timing term %.1f ms per touchdown, metrics %.1f ms\n", term_ms,
              metrics_ms);
  EXPECT_NEAR(term_ms, metrics_ms, 4.0);
}

// The planar-velocity reward is against the command as PolicyCore shapes it (what the policy
// sees), unless reward_shaped_velocity is off: in the first 0.4 s after a 2 m/s command from
// rest the shaped command is still below 0.2 m/s, so the robot standing near it is tracking it.
TEST(LocomotionEnv, VelocityRewardTargetsTheShapedCommand) {
  auto planar_kernel = [](bool shaped) {
    qt::LocomotionEnvConfig c = small(2);
    c.reward_shaped_velocity = shaped;
    fw::Commands cmd;
    cmd.vx_mps = 2.0f;
    cmd.freq_hz = 2.0f;
    return logged_over_fixed_command(c, cmd, 20, "tracking_kernel");
  };
  const double shaped = planar_kernel(true), commanded = planar_kernel(false);
  std::printf("planar-velocity kernel over the first 0.4 s of a 2 m/s command: shaped %.3f, commanded %.3f\n", shaped,
              commanded);
  EXPECT_GT(shaped, 0.8);      // |v - v_shaped| < 0.2 m/s
  EXPECT_LT(commanded, 0.01);  // exp(-(2 - v)^2 / 0.25) with v < 0.3
}

// --straight-share: the share of commands drawn without lateral speed and yaw rate; forward
// speeds still drawn over the level's range. Off, the stream of commands is the earlier one.
TEST(LocomotionEnv, StraightShareDrawsStraightLineCommands) {
  auto straight_count = [](float prob, int* moving) {
    qt::LocomotionEnvConfig c = small(64, 11);
    c.start_level = 4;
    c.ranges.straight_prob = prob;
    int straight = 0;
    *moving = 0;
    for (const fw::Commands& cmd : commands_at_reset(c)) {
      if (cmd.vy_mps == 0.0f && cmd.wz_rad_s == 0.0f) ++straight;
      if (cmd.vx_mps != 0.0f) ++*moving;
    }
    return straight;
  };
  int moving_all = 0, moving_none = 0;
  const int all = straight_count(1.0f, &moving_all);
  const int none = straight_count(0.0f, &moving_none);
  EXPECT_EQ(all, 64);
  EXPECT_GE(moving_all, 48);  // only the zero-command share (0.1) stands still
  EXPECT_LE(none, 16);        // without it: only zero commands are straight
  EXPECT_GE(moving_none, 48);
}

// --vx-min: the lowest forward speed of every level's band; the other gaits keep their own
// floor (other_gait_vx_min). Unset, the level's own band.
TEST(LocomotionEnv, VxMinWidensTheBackwardBand) {
  auto lowest = [](float vx_min, float* lowest_other) {
    qt::LocomotionEnvConfig c = small(256, 13);
    c.start_level = 4;  // band -1.0 .. 2.5
    c.ranges.vx_min = vx_min;
    c.ranges.zero_command_prob = 0.0f;
    float lo = 10.0f;
    *lowest_other = 10.0f;
    for (const fw::Commands& cmd : commands_at_reset(c)) {
      float& slot = cmd.gait == fw::Gait::Trot ? lo : *lowest_other;
      slot = std::min(slot, cmd.vx_mps);
    }
    return lo;
  };
  float other_default = 0.0f, other_wide = 0.0f;
  const float level = lowest(100.0f, &other_default);
  const float wide = lowest(-1.5f, &other_wide);
  EXPECT_GE(level, -1.0f);
  EXPECT_LT(wide, -1.1f);   // ~70 trot draws in 256 envs: the lowest of them well below -1.0
  EXPECT_GE(wide, -1.5f);
  EXPECT_GE(other_wide, -0.3f);  // pronk, pace, bound: their own floor
}

// --position-along-max reaches the board's loop in the env: with the position hold on and no
// reach along the path the forward command the policy sees is the shaped command, as without the
// hold; with the reach the hold corrects it (zero actions: the reference gait, mu 1.0, 1.0 m/s).
TEST(LocomotionEnv, PositionHoldReachAlongThePathReachesTheLoop) {
  auto seen_vx = [](float gain, std::optional<float> along) {
    qt::LocomotionEnvConfig c = small(1, 21);
    c.stagger_episodes = false;
    c.position_gain = gain;
    c.position_v_max_along_mps = along;
    qt::LocomotionEnv env(c);
    fw::Commands cmd;
    cmd.vx_mps = 1.0f;
    env.set_fixed_commands(0, cmd);
    env.set_floor(0, sim::CombineMode::Multiply, 1.0f);
    Rollout r(env);
    env.reset_all(r.obs.data(), r.cobs.data());
    std::vector<float> vx;
    for (int t = 0; t < 150; ++t) {
      env.step(r.act.data(), r.obs.data(), r.cobs.data(), r.rew.data(), r.done.data(), r.to.data());
      vx.push_back(r.obs[6]);  // commanded vx as the policy sees it (observation.hpp)
    }
    return vx;
  };
  const std::vector<float> off = seen_vx(0.0f, std::nullopt);
  const std::vector<float> none = seen_vx(0.5f, 0.0f);
  const std::vector<float> reach = seen_vx(0.5f, 0.3f);
  float d_none = 0.0f, d_reach = 0.0f;
  for (size_t t = 0; t < off.size(); ++t) {
    d_none = std::max(d_none, std::fabs(none[t] - off[t]));
    d_reach = std::max(d_reach, std::fabs(reach[t] - off[t]));
  }
  EXPECT_LT(d_none, 0.01f);
  EXPECT_GT(d_reach, 0.01f);
  EXPECT_LE(d_reach, 0.3f + 1e-5f);
}

// --com-min: the lowest CoM offset of every level's band, so that the targets' -0.10 m is inside
// the band rather than at its edge. Unset, the level's band (-0.10 m from level 3).
TEST(LocomotionEnv, ComMinWidensTheCoMBand) {
  auto range = [](std::optional<float> com_min) {
    qt::LocomotionEnvConfig c = small(256, 17);
    c.start_level = 4;
    c.ranges.com_min_m = com_min;
    float lo = 1.0f, hi = -1.0f;
    for (const fw::Commands& cmd : commands_at_reset(c)) {
      lo = std::min(lo, cmd.com_height_offset_m);
      hi = std::max(hi, cmd.com_height_offset_m);
    }
    return std::pair<float, float>(lo, hi);
  };
  const auto level = range(std::nullopt);
  const auto wide = range(-0.13f);
  EXPECT_GE(level.first, -0.10f);
  EXPECT_LT(level.first, -0.09f);
  EXPECT_LT(wide.first, -0.115f);  // 256 uniform draws over 0.16 m: the lowest within 2 cm of -0.13
  EXPECT_GE(wide.first, -0.13f);
  EXPECT_LE(wide.second, 0.03f);   // the top of the band is unchanged
}

// The swing-height term: the reference gait (zero residual) lifts its swing feet along the
// commanded apex, so it costs a small fraction of what feet that stayed down through their
// swings would (sum_f (1 - C_f) z_target^2, the same schedule); a higher commanded apex that
// the feet do not follow exactly costs more than that small share, never nothing.
TEST(LocomotionEnv, SwingHeightTermFollowsTheCommandedApex) {
  auto term = [](float apex_m, double* held_down) {
    qt::LocomotionEnvConfig c = small(2);
    c.reward.weight.fill(0.0);
    c.reward.weight[qt::kRewSwingHeight] = -1.0;
    fw::Commands cmd;
    cmd.vx_mps = 0.5f;
    cmd.freq_hz = 2.5f;
    cmd.swing_height_m = apex_m;
    // Feet held at z = 0: the schedule's mean of sum_f (1 - C_f) target^2, duty 0.5 and
    // (1 - cos)^2 / 4 averaging 3/8 over the swing: 4 feet x 0.5 x 3/8 x apex^2.
    *held_down = 4.0 * 0.5 * 0.375 * apex_m * apex_m;
    return -logged_over_fixed_command(c, cmd, 100, "rew_swing_height");
  };
  double held_low = 0.0, held_high = 0.0;
  const double low = term(0.06, &held_low), high = term(0.12, &held_high);
  std::printf("swing-height term, reference gait: apex 0.06 m %.2e (held down %.2e), 0.12 m %.2e (held down %.2e)\n",
              low, held_low, high, held_high);
  EXPECT_GT(low, 0.0);
  EXPECT_LT(low, 0.25 * held_low);
  EXPECT_LT(high, 0.25 * held_high);
}
