// The left-right mirror maps of the policy's observation and action (mirror.hpp): involutions,
// and in agreement with the physics: a robot walking the mirrored command sees the mirrored
// observation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "quadfx/fw/observation.hpp"
#include "quadfx/train/locomotion_env.hpp"
#include "quadfx/train/mirror.hpp"

namespace qt = quadfx::train;
namespace fw = quadfx::fw;
namespace sim = quadfx::sim;

TEST(Mirror, MapsAreInvolutionsAndSignedPermutations) {
  auto check = [](const auto& m, int n) {
    std::vector<float> x(static_cast<std::size_t>(n)), y(x.size()), z(x.size());
    std::vector<int> hits(x.size(), 0);
    for (int i = 0; i < n; ++i) {
      x[static_cast<std::size_t>(i)] = 0.37f * static_cast<float>(i) - 3.0f;
      ++hits[static_cast<std::size_t>(m.source[static_cast<std::size_t>(i)])];
      EXPECT_EQ(std::fabs(m.sign[static_cast<std::size_t>(i)]), 1.0f);
    }
    for (int h : hits) EXPECT_EQ(h, 1);  // a permutation
    m.apply(x.data(), y.data());
    m.apply(y.data(), z.data());
    for (int i = 0; i < n; ++i) EXPECT_EQ(z[static_cast<std::size_t>(i)], x[static_cast<std::size_t>(i)]) << i;
  };
  check(qt::mirror_observation(), fw::kPolicyObsSize);
  check(qt::mirror_action(), fw::kActionSize);
  // What the layout says: FL's hip action becomes FR's, negated; the thigh keeps its sign.
  const auto& a = qt::mirror_action();
  EXPECT_EQ(a.source[3], 0);
  EXPECT_EQ(a.sign[3], -1.0f);
  EXPECT_EQ(a.source[4], 1);
  EXPECT_EQ(a.sign[4], 1.0f);
  EXPECT_EQ(qt::mirror_observation().sign[fw::PolicyObsLayout::kCommandVel + 2], -1.0f);  // wz
}

// The reference gait (zero residual) bounding sideways and turning, against the same gait with
// lateral speed and yaw rate negated: the bound's phases are their own mirror, so over the same
// window the mean observation of one run is the mirror of the other's. The commands make the
// lateral channels clearly differ between the runs (yaw rate, gravity y, the rear hips' angles),
// so a wrong sign or a leg pair not exchanged there breaks the comparison.
TEST(Mirror, MirroredCommandGivesTheMirroredObservation) {
  qt::LocomotionEnvConfig c;
  c.num_envs = 2;
  c.threads = 2;
  c.seed = 5;
  c.curriculum = false;
  c.stagger_episodes = false;
  c.ranges.motor_strength_min = c.ranges.motor_strength_max = 1.0f;
  c.ranges.added_mass_min_kg = c.ranges.added_mass_max_kg = 0.0f;
  qt::LocomotionEnv env(c);
  for (int i = 0; i < 2; ++i) {
    fw::Commands cmd;
    cmd.gait = fw::Gait::Bound;
    cmd.vx_mps = 0.5f;
    cmd.vy_mps = i == 0 ? 0.4f : -0.4f;
    cmd.wz_rad_s = i == 0 ? 0.6f : -0.6f;
    cmd.freq_hz = 3.0f;
    env.set_fixed_commands(i, cmd);
    env.set_floor(i, sim::CombineMode::Multiply, 1.0f);
  }
  const int n = env.num_envs(), od = env.obs_dim();
  std::vector<float> obs(static_cast<std::size_t>(n * od)), cobs(static_cast<std::size_t>(n * env.critic_obs_dim())),
      rew(2), act(static_cast<std::size_t>(n * env.act_dim()), 0.0f);
  std::vector<std::uint8_t> done(2), to(2);
  env.reset_all(obs.data(), cobs.data());
  std::vector<double> mean_a(static_cast<std::size_t>(od), 0.0), mean_b(mean_a.size(), 0.0), sq(mean_a.size(), 0.0);
  int samples = 0;
  for (int t = 0; t < 200; ++t) {
    env.step(act.data(), obs.data(), cobs.data(), rew.data(), done.data(), to.data());
    ASSERT_EQ(done[0] + done[1], 0) << "the reference bound fell at step " << t;
    if (t < 50) continue;  // 1 s to settle from the reset pose
    for (int k = 0; k < od; ++k) {
      const float xa = obs[static_cast<std::size_t>(k)], xb = obs[static_cast<std::size_t>(od + k)];
      mean_a[static_cast<std::size_t>(k)] += xa;
      mean_b[static_cast<std::size_t>(k)] += xb;
      sq[static_cast<std::size_t>(k)] += 0.5 * (xa * xa + xb * xb);
    }
    ++samples;
  }
  std::vector<float> a(mean_a.size()), b(mean_a.size()), mirrored(mean_a.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    a[k] = static_cast<float>(mean_a[k] / samples);
    b[k] = static_cast<float>(mean_b[k] / samples);
  }
  qt::mirror_observation().apply(a.data(), mirrored.data());
  // A rate's mean (omega, qd) is a small difference of large swings, noise from the reset's
  // random pose; a rate is compared only where its mean is systematic (a quarter of its RMS or
  // more, e.g. the yaw rate). Positions, gravity, commands, phases and contacts always are.
  using L = fw::PolicyObsLayout;
  int lateral = 0, compared = 0;  // channels where the two runs differ clearly / that are compared
  for (int k = 0; k < od; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const bool rate = (k >= L::kOmega && k < L::kOmega + 3) || (k >= L::kJointVel && k < L::kJointVel + 12);
    const float rms = static_cast<float>(std::sqrt(sq[i] / samples));
    const float scale = std::max({std::fabs(a[i]), std::fabs(b[i]), 0.02f});
    if (rate && scale < 0.25f * rms) continue;
    ++compared;
    if (std::fabs(a[i] - b[i]) > 0.3f * scale) {
      ++lateral;
      std::printf("  %s: %+.3f / %+.3f\n", fw::policy_obs_name(k), a[i], b[i]);
    }
    EXPECT_NEAR(mirrored[i], b[i], 0.15f * scale + 0.01f) << fw::policy_obs_name(k) << ": run A " << a[i];
  }
  EXPECT_GE(compared, 40);
  std::printf("channels compared %d of %d, of them differing between the two runs %d\n", compared, od, lateral);
  EXPECT_GE(lateral, 5);  // the lateral commands, yaw rate, gravity y and the rear hips
}
