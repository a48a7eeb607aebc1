// PPO in LibTorch with rsl_rl semantics (the algorithm of legged_gym / walk-these-ways):
// Gaussian actor with a state-independent log-std, separate critic, GAE, clipped surrogate,
// clipped value loss, entropy bonus, advantage normalisation over the batch, gradient-norm
// clipping and the KL-adaptive learning rate, plus a running mean/std observation normaliser
// whose statistics are exported into the model spec (the firmware applies the same).
//
// Parameter names follow rsl_rl so a state_dict exported from here reads like one from
// legged_gym: actor.0.weight, actor.0.bias, actor.2.weight, ... critic.0.weight, ...
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "quadfx/train/shards.hpp"
#include "quadfx/train/vec_env.hpp"

namespace quadfx::train {

struct PpoConfig {
  std::vector<int> actor_hidden{256, 128, 64};
  std::vector<int> critic_hidden{256, 128, 64};
  float init_std = 1.0f;
  int steps_per_env = 24;     // rollout length per iteration
  int epochs = 5;
  int minibatches = 4;
  float clip = 0.2f;
  float value_loss_coef = 1.0f;
  float entropy_coef = 0.01f;
  float gamma = 0.99f;
  float lambda = 0.95f;
  float learning_rate = 1e-3f;
  float max_grad_norm = 1.0f;
  float desired_kl = 0.01f;   // <= 0 switches the adaptive schedule off
  float lr_min = 1e-5f;
  float lr_max = 1e-2f;
  bool normalize_obs = true;
  float obs_clip = 0.0f;      // clip normalised observations to +-obs_clip (0 = no clip)
  // Anchor (see Ppo::set_anchor): loss += anchor_coef * mean over anchored samples of
  // sum_j (mu_j - mu_anchor_j)^2 / (2 sigma_anchor_j^2), the KL to the anchor policy at equal std.
  float anchor_coef = 0.0f;
  // Mirror loss (left-right symmetry, rsl_rl's symmetry loss): loss += mirror_coef * mean over
  // the minibatch of sum_j (mu(M_o o)_j - (M_a mu(o))_j)^2, where M_o / M_a are the signed
  // permutations of the observation and the action (out[i] = sign[i] * in[source[i]]) applied
  // to the raw observation before normalisation. Empty maps or 0: off.
  float mirror_coef = 0.0f;
  std::vector<std::int64_t> mirror_obs_source, mirror_act_source;
  std::vector<float> mirror_obs_sign, mirror_act_sign;
  // Threads the update's forward and backward passes run on, with more than one local shard:
  // each thread takes whole shards (shard l on thread l mod T) on its own copy of the network,
  // so the gradients, losses and steps are those of the shards computed one after the other,
  // bit for bit. 1: this thread alone.
  int learner_threads = 1;
};

/// Running mean / variance (parallel Welford merge of batch statistics).
struct RunningNormalizerImpl : torch::nn::Module {
  explicit RunningNormalizerImpl(int dim);
  /// Fold a batch [B x dim] into the statistics.
  void update(const torch::Tensor& x);
  /// Fold a batch of n rows with mean and (biased) variance [dim] (float64) into the statistics.
  void merge(double n, const torch::Tensor& batch_mean, const torch::Tensor& batch_var);
  /// With more than one shard: the rows of x are this process's shards (equal row counts); each
  /// shard's statistics are merged in shard order. One shard: update(x).
  void update(const torch::Tensor& x, const ShardGroup* shards);
  torch::Tensor normalize(const torch::Tensor& x) const;
  torch::Tensor stddev() const;
  torch::Tensor mean, var, count;  // buffers: [dim], [dim], [1] (float64 count)
  double eps = 1e-2;               // std floor (in units of the observation)
};
TORCH_MODULE(RunningNormalizer);

struct ActorCriticImpl : torch::nn::Module {
  ActorCriticImpl(int obs_dim, int critic_obs_dim, int act_dim, const std::vector<int>& actor_hidden,
                  const std::vector<int>& critic_hidden, float init_std);
  torch::Tensor action_mean(const torch::Tensor& obs) { return actor->forward(obs); }
  torch::Tensor value(const torch::Tensor& critic_obs) { return critic->forward(critic_obs); }
  torch::Tensor action_std() const { return log_std.exp(); }
  torch::nn::Sequential actor{nullptr};
  torch::nn::Sequential critic{nullptr};
  torch::Tensor log_std;
};
TORCH_MODULE(ActorCritic);

/// Build an nn.Sequential of Linear/ELU layers: in -> hidden... -> out, indices as PyTorch's.
torch::nn::Sequential make_mlp(int in, const std::vector<int>& hidden, int out);

/// Diagonal-Gaussian helpers.
torch::Tensor gaussian_log_prob(const torch::Tensor& x, const torch::Tensor& mu, const torch::Tensor& std);
torch::Tensor gaussian_entropy(const torch::Tensor& std);  // summed over the last dim
torch::Tensor gaussian_kl(const torch::Tensor& mu_old, const torch::Tensor& std_old,
                          const torch::Tensor& mu, const torch::Tensor& std);  // KL(old || new)

/// Rollout buffer [T x N x dim] with GAE.
struct RolloutStorage {
  RolloutStorage(int steps, int envs, int obs_dim, int critic_obs_dim, int act_dim);
  void clear() { step = 0; }
  bool full() const { return step >= steps; }
  /// GAE returns; the advantages are normalised by their mean and std over the whole run
  /// (every shard's envs; `shards` nullptr: this storage alone).
  void compute_returns(const torch::Tensor& last_values, float gamma, float lambda,
                       const ShardGroup* shards = nullptr);
  int steps, envs, step = 0;
  torch::Tensor obs, critic_obs, actions, rewards, dones, values, log_probs, mu, sigma, returns,
      advantages;
  torch::Tensor anchor_mu, anchor_w;  // [T x N x act], [T x N]: the anchor's action mean, weight
  torch::Tensor anchor_sigma;         // [act]: the anchor's action std
};

struct UpdateStats {
  double value_loss = 0, surrogate_loss = 0, entropy = 0, kl = 0, learning_rate = 0;
  double anchor_loss = 0;  // the KL-like anchor term before its coefficient (0 without anchor)
  double mirror_loss = 0;  // the mirror term before its coefficient (0 without it)
  // Wall time of the update's parts, s: forward passes and losses, backward, gradient clip +
  // Adam step, and the KL / adaptive learning rate bookkeeping (batch gathering included in forward).
  double forward_s = 0, backward_s = 0, optimizer_s = 0, kl_s = 0;
};

/// A frozen actor (an exported policy) the trained one is held close to on some samples.
struct AnchorPolicy {
  torch::nn::Sequential actor{nullptr};
  torch::Tensor obs_mean, obs_std, action_std;  // its own input normalisation and noise
  float obs_clip = 0.0f;
  bool defined() const { return !actor.is_empty(); }
  /// Action mean for raw observations [N x obs_dim].
  torch::Tensor action_mean(const torch::Tensor& raw_obs);
};

/// PPO: owns the actor-critic, the optimiser and the normaliser.
class Ppo {
 public:
  Ppo(int obs_dim, int critic_obs_dim, int act_dim, const PpoConfig& cfg);
  const PpoConfig& config() const { return cfg_; }
  ActorCritic& model() { return model_; }
  RunningNormalizer& obs_normalizer() { return obs_norm_; }
  RunningNormalizer& critic_normalizer() { return critic_norm_; }
  torch::optim::Adam& optimizer() { return *optimizer_; }
  double learning_rate() const { return lr_; }
  void set_learning_rate(double lr);

  /// Normalise observations, optionally folding them into the running statistics first.
  torch::Tensor norm_obs(const torch::Tensor& obs, bool update);
  /// norm_obs(obs, false): the current statistics, clipped as the policy sees them.
  torch::Tensor norm_obs_stats(const torch::Tensor& obs) const;
  torch::Tensor norm_critic_obs(const torch::Tensor& critic_obs, bool update);
  /// The shards of the run this learner is one part of (nullptr: this process alone). With W
  /// shards each minibatch's loss and gradient are summed per shard, in shard order, and every
  /// process takes the same optimiser step (shards.hpp).
  void set_shards(const ShardGroup* shards) { shards_ = shards; }
  /// One PPO update over a full storage (returns must be computed). With actor_frozen only
  /// the critic learns (value loss alone; the learning rate is not adapted).
  UpdateStats update(RolloutStorage& storage, bool actor_frozen = false);
  /// The mirror term for normalised observations [B x obs] and their action means [B x act].
  torch::Tensor mirror_loss(const torch::Tensor& norm_obs, const torch::Tensor& mu);

 private:
  torch::Tensor mirror_loss(ActorCritic& net, const torch::Tensor& norm_obs, const torch::Tensor& mu);
  /// The networks of the learner threads: model_ and learner_threads - 1 copies, set to its
  /// parameters.
  void sync_learner_copies();
  PpoConfig cfg_;
  ActorCritic model_;
  RunningNormalizer obs_norm_;
  RunningNormalizer critic_norm_;
  std::unique_ptr<torch::optim::Adam> optimizer_;
  double lr_;
  torch::Tensor mirror_obs_src_, mirror_obs_sign_, mirror_act_src_, mirror_act_sign_;
  const ShardGroup* shards_ = nullptr;
  int obs_dim_, critic_obs_dim_, act_dim_;
  std::vector<ActorCritic> learner_nets_;  // [0] is model_
};

/// Progress of one iteration, handed to the runner's callback.
struct IterationInfo {
  int iteration = 0;        // 0-based, counts across resumes
  int total_iterations = 0; // last iteration + 1 of this run
  double steps_per_s = 0;   // environment steps per wall second, whole iteration
  double collect_s = 0, learn_s = 0;
  double policy_s = 0;  // of collect_s: the actor/critic forward passes and storage writes
  double mean_return = 0;   // mean undiscounted return of episodes finished so far (window)
  double mean_episode_len = 0;
  double mean_step_reward = 0;
  UpdateStats update;
  LogItems env_log;
  double eta_s = 0;
  std::int64_t total_steps = 0;
};

/// rsl_rl's OnPolicyRunner: rollout, GAE, update; checkpoints with everything needed to
/// resume bit-for-bit in structure (model, optimiser, normalisers, iteration, RNG, env state).
class OnPolicyRunner {
 public:
  /// `shards`: the run's shards (env.num_envs() is this process's envs, env indices offset by
  /// the layout's env_begin; nullptr: one process, one shard). Every process runs learn();
  /// the root alone calls on_iteration and writes checkpoints.
  OnPolicyRunner(VecEnv& env, const PpoConfig& cfg, std::uint64_t seed, const ShardGroup* shards = nullptr);
  Ppo& ppo() { return ppo_; }
  int iteration() const { return iteration_; }
  std::int64_t total_steps() const { return total_steps_; }
  /// Run until `until_iteration` (exclusive). The callback sees every iteration; a
  /// checkpoint is written every `checkpoint_every` iterations and at the end if path given.
  void learn(int until_iteration, const std::function<void(const IterationInfo&)>& on_iteration,
             const std::string& checkpoint_path = {}, int checkpoint_every = 50);
  void save(const std::string& path);  // write temp file, then rename
  void load(const std::string& path);
  /// Deterministic action (mean) for raw observations [N x obs_dim].
  torch::Tensor act_inference(const torch::Tensor& raw_obs);
  /// Start counting from an earlier run's figures (a run initialised from an exported policy).
  void set_progress(int iteration, std::int64_t total_steps) {
    iteration_ = iteration;
    total_steps_ = total_steps;
  }
  /// Only the critic learns until this iteration (a fresh critic under a trained actor).
  void freeze_actor_until(int iteration) { actor_frozen_until_ = iteration; }
  /// Hold the actor near `anchor` on the samples the env weights (VecEnv::anchor_weights);
  /// the strength is PpoConfig::anchor_coef.
  void set_anchor(AnchorPolicy anchor) { anchor_ = std::move(anchor); }

 private:
  VecEnv& env_;
  Ppo ppo_;
  RolloutStorage storage_;
  std::vector<float> obs_, critic_obs_, rewards_;
  std::vector<std::uint8_t> dones_, time_outs_;
  std::vector<double> ep_return_;
  std::vector<int> ep_len_;
  std::vector<double> finished_returns_, finished_lens_;
  int iteration_ = 0;
  std::int64_t total_steps_ = 0;
  int actor_frozen_until_ = 0;
  AnchorPolicy anchor_;
  std::vector<float> anchor_w_;
  bool started_ = false;
  const ShardGroup* shards_ = nullptr;
  ShardLayout layout_;
};

}  // namespace quadfx::train
