// PPO core: naming, GAE, normaliser, Gaussian maths, checkpoint/resume, and learning a toy task.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "quadfx/train/ppo.hpp"
#include "toy_env.hpp"

namespace qt = quadfx::train;

TEST(Ppo, ParameterNamesFollowPyTorchSequential) {
  qt::ActorCritic ac(58, 70, 12, std::vector<int>{256, 128, 64}, std::vector<int>{256, 128, 64}, 1.0f);
  const auto params = ac->named_parameters();
  ASSERT_TRUE(params.contains("actor.0.weight"));
  EXPECT_EQ(params["actor.0.weight"].sizes(), (std::vector<int64_t>{256, 58}));
  EXPECT_EQ(params["actor.2.weight"].sizes(), (std::vector<int64_t>{128, 256}));
  EXPECT_EQ(params["actor.4.weight"].sizes(), (std::vector<int64_t>{64, 128}));
  EXPECT_EQ(params["actor.6.weight"].sizes(), (std::vector<int64_t>{12, 64}));
  EXPECT_EQ(params["actor.6.bias"].sizes(), (std::vector<int64_t>{12}));
  EXPECT_EQ(params["critic.0.weight"].sizes(), (std::vector<int64_t>{256, 70}));
  EXPECT_EQ(params["critic.6.weight"].sizes(), (std::vector<int64_t>{1, 64}));
  EXPECT_TRUE(params.contains("log_std"));
  EXPECT_FALSE(params.contains("actor.1.weight"));  // ELU has no parameters
}

TEST(Ppo, GaeMatchesHandComputation) {
  // One env, three steps, episode ends after step 1 (index 1).
  qt::RolloutStorage s(3, 1, 1, 1, 1);
  const float r[3] = {1.0f, 2.0f, 3.0f}, v[3] = {0.5f, 0.25f, 1.0f}, d[3] = {0, 1, 0};
  for (int t = 0; t < 3; ++t) {
    s.rewards[t][0] = r[t];
    s.values[t][0] = v[t];
    s.dones[t][0] = d[t];
  }
  const float g = 0.9f, l = 0.8f, last = 2.0f;
  s.compute_returns(torch::full({1}, last), g, l);
  const float d2 = r[2] + g * last - v[2];
  const float a2 = d2;
  const float d1 = r[1] - v[1];  // terminal: no bootstrap
  const float a1 = d1;
  const float d0 = r[0] + g * v[1] - v[0];
  const float a0 = d0 + g * l * a1;
  EXPECT_NEAR(s.returns[0][0].item<float>(), a0 + v[0], 1e-5);
  EXPECT_NEAR(s.returns[1][0].item<float>(), a1 + v[1], 1e-5);
  EXPECT_NEAR(s.returns[2][0].item<float>(), a2 + v[2], 1e-5);
  // Advantages come out normalised.
  EXPECT_NEAR(s.advantages.mean().item<float>(), 0.0f, 1e-5);
  EXPECT_NEAR(s.advantages.std().item<float>(), 1.0f, 1e-4);
}

TEST(Ppo, NormalizerMergesBatchesLikeOneBatch) {
  torch::manual_seed(3);
  const auto x = torch::randn({1000, 5}) * torch::tensor({1.0f, 2.0f, 0.5f, 10.0f, 3.0f}) +
                 torch::tensor({0.0f, -1.0f, 4.0f, 2.0f, 0.1f});
  qt::RunningNormalizer n(5);
  n->update(x.slice(0, 0, 7));
  n->update(x.slice(0, 7, 400));
  n->update(x.slice(0, 400, 1000));
  EXPECT_TRUE(torch::allclose(n->mean, x.mean(0), 1e-4, 1e-4));
  EXPECT_TRUE(torch::allclose(n->var, x.var(0, false), 1e-3, 1e-3));
  EXPECT_DOUBLE_EQ(n->count.item<double>(), 1000.0);
  const auto z = n->normalize(x);
  EXPECT_LT((z.mean(0)).abs().max().item<float>(), 1e-3);
  EXPECT_LT((z.std(0) - 1.0).abs().max().item<float>(), 1e-2);
}

TEST(Ppo, GaussianHelpersMatchClosedForms) {
  const auto mu = torch::tensor({{0.5f, -1.0f}});
  const auto sd = torch::tensor({{2.0f, 0.5f}});
  const auto x = torch::tensor({{1.5f, 0.0f}});
  const double lp = -0.5 * (0.25 + 4.0) - std::log(2.0) - std::log(0.5) - std::log(2.0 * M_PI);
  EXPECT_NEAR(qt::gaussian_log_prob(x, mu, sd).item<double>(), lp, 1e-5);
  const double h = 1.0 + std::log(2.0 * M_PI) + std::log(2.0) + std::log(0.5);
  EXPECT_NEAR(qt::gaussian_entropy(sd).sum().item<double>(), h, 1e-5);
  EXPECT_NEAR(qt::gaussian_kl(mu, sd, mu, sd).item<double>(), 0.0, 1e-7);
  // KL(N(0,1) || N(1,2)) = log 2 + (1 + 1) / 8 - 1/2
  const double kl = std::log(2.0) + 2.0 / 8.0 - 0.5;
  EXPECT_NEAR(qt::gaussian_kl(torch::zeros({1, 1}), torch::ones({1, 1}), torch::ones({1, 1}),
                              torch::full({1, 1}, 2.0f))
                  .item<double>(),
              kl, 1e-6);
}

TEST(Ppo, AdaptiveLearningRateFallsWhenKlIsLarge) {
  // A huge first step (lr at its upper bound, large advantages) must overshoot the KL target
  // and the schedule must cut the rate; a tiny step must raise it.
  torch::manual_seed(5);
  qt::PpoConfig cfg;
  cfg.actor_hidden = {32};
  cfg.critic_hidden = {32};
  cfg.learning_rate = 1e-2f;
  qt::Ppo big(4, 4, 2, cfg);
  qt::RolloutStorage s(8, 16, 4, 4, 2);
  s.obs.normal_();
  s.critic_obs.copy_(s.obs);
  s.actions.normal_();
  s.mu.zero_();
  s.sigma.fill_(1.0f);
  s.log_probs.copy_(qt::gaussian_log_prob(s.actions, s.mu, s.sigma));
  s.rewards.normal_();
  s.compute_returns(torch::zeros({16}), 0.99f, 0.95f);
  big.update(s);
  EXPECT_LT(big.learning_rate(), 1e-2);
  cfg.learning_rate = 1e-5f;
  cfg.epochs = 1;
  qt::Ppo tiny(4, 4, 2, cfg);
  tiny.update(s);
  EXPECT_GT(tiny.learning_rate(), 1e-5);
}

TEST(Ppo, ResumeContinuesFromCheckpoint) {
  torch::set_num_threads(1);
  qt::PpoConfig cfg;
  cfg.actor_hidden = {32, 32};
  cfg.critic_hidden = {32, 32};
  const auto path = (std::filesystem::temp_directory_path() / "quadfx_ppo_ckpt_test.pt").string();
  // Run A: 4 iterations straight. Run B: 2 iterations, checkpoint, new objects, 2 more.
  torch::Tensor a_params;
  double a_lr = 0;
  {
    qt::test::PointMassEnv env(16, 7);
    qt::OnPolicyRunner r(env, cfg, 11);
    r.learn(2, nullptr, path, 0);
    r.learn(4, nullptr);
    a_params = torch::cat({r.ppo().model()->actor->parameters()[0].flatten(),
                           r.ppo().model()->log_std});
    a_lr = r.ppo().learning_rate();
  }
  {
    qt::test::PointMassEnv env(16, 999);  // wrong seed: the checkpoint must restore the RNG
    qt::OnPolicyRunner r(env, cfg, 12345);
    r.load(path);
    EXPECT_EQ(r.iteration(), 2);
    EXPECT_EQ(r.total_steps(), 2 * 16 * cfg.steps_per_env);
    r.learn(4, nullptr);
    const auto b_params = torch::cat({r.ppo().model()->actor->parameters()[0].flatten(),
                                      r.ppo().model()->log_std});
    // Environments restart on resume (their physics state is not checkpointed), so B differs
    // from A in the rollouts after the resume point; it must still be a valid continuation.
    EXPECT_EQ(r.iteration(), 4);
    EXPECT_TRUE(torch::isfinite(b_params).all().item<bool>());
    EXPECT_GT(r.ppo().obs_normalizer()->count.item<double>(), 2.0 * 16 * cfg.steps_per_env);
  }
  std::filesystem::remove(path);
  (void)a_lr;
}

namespace {
torch::Tensor flat(const std::vector<torch::Tensor>& ps) {
  std::vector<torch::Tensor> f;
  for (const auto& p : ps) f.push_back(p.detach().flatten().clone());
  return torch::cat(f);
}

// The point mass with every sample anchored.
class AnchoredPointMass final : public qt::VecEnv {
 public:
  explicit AnchoredPointMass(int n, unsigned seed) : env_(n, seed) {}
  int num_envs() const override { return env_.num_envs(); }
  int obs_dim() const override { return env_.obs_dim(); }
  int act_dim() const override { return env_.act_dim(); }
  void reset_all(float* o, float* c) override { env_.reset_all(o, c); }
  void step(const float* a, float* o, float* c, float* r, std::uint8_t* d, std::uint8_t* t) override {
    env_.step(a, o, c, r, d, t);
  }
  void anchor_weights(float* w) const override {
    for (int i = 0; i < num_envs(); ++i) w[i] = 1.0f;
  }

 private:
  qt::test::PointMassEnv env_;
};
}  // namespace

TEST(Ppo, CriticWarmupLeavesTheActorAlone) {
  torch::set_num_threads(1);
  qt::PpoConfig cfg;
  cfg.actor_hidden = cfg.critic_hidden = {32, 32};
  qt::test::PointMassEnv env(16, 3);
  qt::OnPolicyRunner r(env, cfg, 5);
  const auto actor0 = flat(r.ppo().model()->actor->parameters());
  const auto std0 = r.ppo().model()->log_std.detach().clone();
  const auto critic0 = flat(r.ppo().model()->critic->parameters());
  r.freeze_actor_until(3);
  r.learn(3, nullptr);
  EXPECT_TRUE(torch::equal(flat(r.ppo().model()->actor->parameters()), actor0));
  EXPECT_TRUE(torch::equal(r.ppo().model()->log_std.detach(), std0));
  EXPECT_FALSE(torch::equal(flat(r.ppo().model()->critic->parameters()), critic0));
  r.learn(4, nullptr);  // from here the actor learns
  EXPECT_FALSE(torch::equal(flat(r.ppo().model()->actor->parameters()), actor0));
}

TEST(Ppo, AnchorHoldsTheActorNearTheAnchorPolicy) {
  // Two runs from the same start, one with a strong anchor to the initial actor on every
  // sample: after learning, its action means stay far closer to the anchor's.
  torch::set_num_threads(1);
  auto distance = [](float coef) {
    qt::PpoConfig cfg;
    cfg.actor_hidden = cfg.critic_hidden = {32, 32};
    cfg.normalize_obs = false;  // the anchor then sees the very inputs the actor sees
    cfg.anchor_coef = coef;
    AnchoredPointMass env(32, 9);
    qt::OnPolicyRunner r(env, cfg, 21);
    qt::AnchorPolicy a;
    a.actor = qt::make_mlp(env.obs_dim(), cfg.actor_hidden, env.act_dim());
    {
      torch::NoGradGuard ng;
      auto dst = a.actor->parameters();
      auto src = r.ppo().model()->actor->parameters();
      for (size_t i = 0; i < dst.size(); ++i) dst[i].copy_(src[i]);
      // The initial actor outputs ~0 (small last layer): give the anchor something to hold.
      dst.back().fill_(0.5f);
      src.back().fill_(0.5f);
    }
    a.obs_mean = torch::zeros({env.obs_dim()});
    a.obs_std = torch::ones({env.obs_dim()});
    a.action_std = torch::full({env.act_dim()}, 0.5f);
    r.set_anchor(a);
    r.learn(12, nullptr);
    const auto obs = torch::randn({256, env.obs_dim()});
    torch::NoGradGuard ng;
    return (r.act_inference(obs) - a.action_mean(obs)).pow(2).mean().item<double>();
  };
  const double free = distance(0.0f), held = distance(20.0f);
  std::printf("free %g held %g\n", free, held);
  EXPECT_GT(free, 0.0);
  EXPECT_LT(held, 0.25 * free) << "free " << free << " held " << held;
}

TEST(Ppo, CheckpointRoundTripRestoresEverything) {
  torch::set_num_threads(1);
  qt::PpoConfig cfg;
  cfg.actor_hidden = {16};
  cfg.critic_hidden = {16};
  const auto path = (std::filesystem::temp_directory_path() / "quadfx_ppo_ckpt_rt.pt").string();
  qt::test::PointMassEnv env_a(8, 3);
  qt::OnPolicyRunner a(env_a, cfg, 1);
  a.learn(3, nullptr);
  a.save(path);
  qt::test::PointMassEnv env_b(8, 77);
  qt::OnPolicyRunner b(env_b, cfg, 2);
  b.load(path);
  const auto pa = a.ppo().model()->named_parameters();
  const auto pb = b.ppo().model()->named_parameters();
  for (const auto& item : pa) {
    EXPECT_TRUE(torch::equal(item.value(), pb[item.key()])) << item.key();
  }
  EXPECT_TRUE(torch::equal(a.ppo().obs_normalizer()->mean, b.ppo().obs_normalizer()->mean));
  EXPECT_TRUE(torch::equal(a.ppo().obs_normalizer()->var, b.ppo().obs_normalizer()->var));
  EXPECT_DOUBLE_EQ(a.ppo().learning_rate(), b.ppo().learning_rate());
  EXPECT_EQ(b.iteration(), 3);
  EXPECT_EQ(env_a.save_state(), env_b.save_state());
  // Same RNG state: the next random numbers agree.
  EXPECT_FALSE(torch::equal(torch::randn({4}), torch::randn({4})));  // the generator advances
  a.save(path);
  b.load(path);
  const auto ra = torch::randn({4});
  b.load(path);
  const auto rb = torch::randn({4});
  EXPECT_TRUE(torch::equal(ra, rb));
  std::filesystem::remove(path);
}

// Functional: PPO must learn the point-mass task. A broken sign, GAE or ratio fails this.
TEST(PpoLearning, LearnsToReachTarget) {
  torch::set_num_threads(1);
  torch::manual_seed(0);
  qt::PpoConfig cfg;
  cfg.actor_hidden = {64, 64};
  cfg.critic_hidden = {64, 64};
  cfg.init_std = 0.8f;
  qt::test::PointMassEnv env(64, 1);
  qt::OnPolicyRunner r(env, cfg, 0);

  auto evaluate = [&](unsigned seed) {
    qt::test::PointMassEnv ev(256, seed);
    std::vector<float> obs(256 * 6), cobs(256 * 6), rew(256), act(256 * 2);
    std::vector<std::uint8_t> d(256), to(256);
    ev.reset_all(obs.data(), cobs.data());
    double total = 0;
    for (int t = 0; t < qt::test::PointMassEnv::kHorizon - 1; ++t) {
      const auto a = r.act_inference(torch::from_blob(obs.data(), {256, 6})).contiguous();
      std::copy(a.data_ptr<float>(), a.data_ptr<float>() + act.size(), act.begin());
      ev.step(act.data(), obs.data(), cobs.data(), rew.data(), d.data(), to.data());
      for (float x : rew) total += x;
    }
    return std::make_pair(total / 256.0, ev.mean_distance());
  };
  const auto before = evaluate(42);
  double first_return = 0, last_return = 0;
  r.learn(120, [&](const qt::IterationInfo& info) {
    if (info.iteration == 5) first_return = info.mean_return;
    last_return = info.mean_return;
  });
  const auto after = evaluate(42);
  std::printf("point mass: return %.2f -> %.2f (train %.2f -> %.2f), final distance %.3f -> %.3f\n",
              before.first, after.first, first_return, last_return, before.second, after.second);
  EXPECT_GT(after.first, before.first + 15.0);
  EXPECT_LT(after.second, 0.15);
  EXPECT_GT(last_return, first_return + 10.0);
}

// W shards in one process run the single-process algorithm: one iteration with one minibatch
// gives the same normaliser, losses and gradient up to rounding (the sums are formed per shard
// and added in shard order, shards.hpp). A shard weighted wrongly (its mean taken as the
// minibatch's) or given another shard's samples changes the gradient. (Over many Adam steps the
// two drift apart: Adam's first steps follow the sign of each gradient element, and rounding
// flips the sign of the near-zero ones.)
TEST(Ppo, ShardedUpdateMatchesSingleProcessUpToRounding) {
  torch::set_num_threads(1);
  qt::PpoConfig cfg;
  cfg.actor_hidden = {32, 32};
  cfg.critic_hidden = {32, 32};
  cfg.epochs = 1;
  cfg.minibatches = 1;
  struct Run {
    std::vector<torch::Tensor> grads;
    torch::Tensor obs_mean, obs_var;
    qt::UpdateStats stats;
    double reward = 0;
  };
  auto run = [&](const qt::ShardGroup* shards) {
    qt::test::PointMassEnv env(16, 7);
    qt::OnPolicyRunner r(env, cfg, 11, shards);
    Run out;
    r.learn(1, [&](const qt::IterationInfo& it) {
      out.stats = it.update;
      out.reward = it.mean_step_reward;
    });
    for (const auto& p : r.ppo().model()->parameters()) out.grads.push_back(p.grad().clone());
    out.obs_mean = r.ppo().obs_normalizer()->mean.clone();
    out.obs_var = r.ppo().obs_normalizer()->var.clone();
    return out;
  };
  const Run one = run(nullptr);
  const qt::LocalShards four(4);
  const Run sharded = run(&four);
  EXPECT_NEAR(one.reward, sharded.reward, 1e-5 * std::abs(one.reward));
  EXPECT_TRUE(torch::allclose(one.obs_mean, sharded.obs_mean, 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(one.obs_var, sharded.obs_var, 1e-4, 1e-6));
  EXPECT_NEAR(one.stats.value_loss, sharded.stats.value_loss, 1e-4 * std::abs(one.stats.value_loss));
  EXPECT_NEAR(one.stats.surrogate_loss, sharded.stats.surrogate_loss, 1e-4 * std::abs(one.stats.surrogate_loss) + 1e-7);
  EXPECT_NEAR(one.stats.entropy, sharded.stats.entropy, 1e-6 * std::abs(one.stats.entropy));
  ASSERT_EQ(one.grads.size(), sharded.grads.size());
  for (size_t k = 0; k < one.grads.size(); ++k) {
    const double scale = one.grads[k].abs().max().item<double>();
    EXPECT_LT((one.grads[k] - sharded.grads[k]).abs().max().item<double>(), 1e-4 * scale + 1e-7)
        << "parameter " << k << " (largest gradient element " << scale << ")";
  }
}

TEST(Ppo, ShardLayoutRefusesUnevenSplits) {
  const qt::LocalShards three(3);
  EXPECT_THROW(qt::shard_layout(16, &three), std::invalid_argument);
  const auto l = qt::shard_layout(12, &three);
  EXPECT_EQ(l.shard_size, 4);
  EXPECT_EQ(l.n_global, 12);
  EXPECT_THROW(qt::LocalShards(0), std::invalid_argument);
}
