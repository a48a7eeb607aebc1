// OnPolicyRunner: rollouts on the env, GAE, the PPO update, checkpoints (rsl_rl's runner).
#include <algorithm>
#include <chrono>
#include <deque>
#include <filesystem>
#include <stdexcept>

#include <ATen/CPUGeneratorImpl.h>

#include "quadfx/train/ppo.hpp"
#include "quadfx/train/sharded_gradient.hpp"

namespace quadfx::train {
namespace {

// Seeds LibTorch's generator before the actor-critic draws its initial weights (LibTorch seeds
// its default generator from the system at start-up): runs with one seed, and the ranks of an
// MPI run, start from the same network.
int obs_dim_after_seeding(const VecEnv& env, std::uint64_t seed) {
  torch::manual_seed(seed);
  return env.obs_dim();
}

}  // namespace

OnPolicyRunner::OnPolicyRunner(VecEnv& env, const PpoConfig& cfg, std::uint64_t seed, const ShardGroup* shards)
    : env_(env),
      ppo_(obs_dim_after_seeding(env, seed), env.critic_obs_dim(), env.act_dim(), cfg),
      storage_(cfg.steps_per_env, env.num_envs(), env.obs_dim(), env.critic_obs_dim(), env.act_dim()),
      shards_(shards),
      layout_(shard_layout(env.num_envs(), shards)) {
  ppo_.set_shards(shards);
  torch::manual_seed(seed);  // the stream after the initial weights, as before they were seeded
  const int n = env.num_envs();
  obs_.resize(static_cast<size_t>(n) * env.obs_dim());
  critic_obs_.resize(static_cast<size_t>(n) * env.critic_obs_dim());
  rewards_.resize(n);
  dones_.resize(n);
  time_outs_.resize(n);
  ep_return_.assign(n, 0.0);
  ep_len_.assign(n, 0);
  anchor_w_.assign(n, 0.0f);
}

torch::Tensor OnPolicyRunner::act_inference(const torch::Tensor& raw_obs) {
  torch::NoGradGuard ng;
  return ppo_.model()->action_mean(ppo_.norm_obs(raw_obs, false));
}

void OnPolicyRunner::learn(int until_iteration,
                           const std::function<void(const IterationInfo&)>& on_iteration,
                           const std::string& checkpoint_path, int checkpoint_every) {
  const int n = env_.num_envs();
  const int od = env_.obs_dim(), cd = env_.critic_obs_dim(), ad = env_.act_dim();
  const float gamma = ppo_.config().gamma;
  if (!started_) {
    env_.reset_all(obs_.data(), critic_obs_.data());
    started_ = true;
  }
  std::deque<double> ret_window, len_window;  // last 200 finished episodes
  using clock = std::chrono::steady_clock;
  const auto run_start = clock::now();
  const int first_iteration = iteration_;
  std::vector<float> act_buf(static_cast<size_t>(n) * ad);
  const ShardLayout& L = layout_;
  const bool sharded = L.shards > 1;
  const bool root = shards_ == nullptr || shards_->is_root();
  // Episodes finished this iteration: (policy step, return, length) in env order per step.
  std::vector<double> finished;
  // A forward pass per local shard, on that shard's rows alone, as its MPI rank runs it.
  auto by_shard = [&](const torch::Tensor& x, const std::function<torch::Tensor(const torch::Tensor&)>& f) {
    return per_shard_rows(L, x, f);
  };
  auto actor = [&](const torch::Tensor& x) { return ppo_.model()->action_mean(x); };
  auto critic = [&](const torch::Tensor& x) { return ppo_.model()->value(x).squeeze(-1); };
  auto anchor = [&](const torch::Tensor& x) { return anchor_.action_mean(x); };

  for (; iteration_ < until_iteration; ++iteration_) {
    const auto t0 = clock::now();
    env_.on_iteration(iteration_);
    storage_.clear();
    std::vector<std::vector<double>> reward_sum(static_cast<size_t>(L.local_shards), std::vector<double>(1, 0.0));
    finished.clear();
    double policy_s = 0.0;
    {
      torch::NoGradGuard ng;
      for (int t = 0; t < storage_.steps; ++t) {
        const auto tp = clock::now();
        const auto obs_raw = torch::from_blob(obs_.data(), {n, od}).clone();
        const auto cobs_raw = torch::from_blob(critic_obs_.data(), {n, cd}).clone();
        const auto o = ppo_.norm_obs(obs_raw, true);
        const auto co = ppo_.norm_critic_obs(cobs_raw, true);
        const auto mu = by_shard(o, actor);
        const auto sigma = ppo_.model()->action_std().expand_as(mu);
        // The noise of every env of the run is drawn in every process (the generators stay in
        // step); each takes its envs' rows.
        const auto noise = sharded ? torch::randn({L.n_global, ad}).slice(0, L.env_begin, L.env_begin + n)
                                   : torch::randn_like(mu);
        const auto a = mu + sigma * noise;
        const auto v = by_shard(co, critic);
        storage_.obs[t].copy_(o);
        storage_.critic_obs[t].copy_(co);
        storage_.actions[t].copy_(a);
        storage_.values[t].copy_(v);
        storage_.log_probs[t].copy_(gaussian_log_prob(a, mu, sigma));
        storage_.mu[t].copy_(mu);
        storage_.sigma[t].copy_(sigma);
        if (anchor_.defined()) {
          if (t == 0) storage_.anchor_sigma = anchor_.action_std;
          storage_.anchor_mu[t].copy_(by_shard(obs_raw, anchor));
          env_.anchor_weights(anchor_w_.data());
          storage_.anchor_w[t].copy_(torch::from_blob(anchor_w_.data(), {n}));
        }

        const auto a_c = a.contiguous();
        std::copy(a_c.data_ptr<float>(), a_c.data_ptr<float>() + act_buf.size(), act_buf.begin());
        policy_s += std::chrono::duration<double>(clock::now() - tp).count();
        env_.step(act_buf.data(), obs_.data(), critic_obs_.data(), rewards_.data(), dones_.data(),
                  time_outs_.data());

        auto r = torch::from_blob(rewards_.data(), {n}).clone();
        auto d = torch::zeros({n});
        auto to = torch::zeros({n});
        auto d_a = d.accessor<float, 1>();
        auto to_a = to.accessor<float, 1>();
        for (int i = 0; i < n; ++i) {
          d_a[i] = static_cast<float>(dones_[i]);
          to_a[i] = static_cast<float>(time_outs_[i]);
          reward_sum[static_cast<size_t>(i / L.shard_size)][0] += rewards_[i];
          ep_return_[i] += rewards_[i];
          ep_len_[i] += 1;
          if (dones_[i]) {
            finished.insert(finished.end(), {static_cast<double>(t), ep_return_[i], static_cast<double>(ep_len_[i])});
            ep_return_[i] = 0.0;
            ep_len_[i] = 0;
          }
        }
        // Bootstrap time-outs with the value of the state the episode was cut in.
        storage_.rewards[t].copy_(r + gamma * v * to);
        storage_.dones[t].copy_(d);
        ++storage_.step;
      }
      const auto cobs_raw = torch::from_blob(critic_obs_.data(), {n, cd}).clone();
      const auto last_v = by_shard(ppo_.norm_critic_obs(cobs_raw, false), critic);
      storage_.compute_returns(last_v, gamma, ppo_.config().lambda, shards_);
    }
    // The run's finished episodes in (step, env) order: each process's list is in that order
    // and the processes hold consecutive envs, so a stable sort by step merges them.
    std::vector<double> all_finished = shards_ != nullptr ? shards_->allgather_concat(finished) : finished;
    std::vector<size_t> order(all_finished.size() / 3);
    for (size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t x, size_t y) { return all_finished[3 * x] < all_finished[3 * y]; });
    for (size_t k : order) {
      ret_window.push_back(all_finished[3 * k + 1]);
      len_window.push_back(all_finished[3 * k + 2]);
      if (ret_window.size() > 200) {
        ret_window.pop_front();
        len_window.pop_front();
      }
    }
    const auto t1 = clock::now();
    const auto stats = ppo_.update(storage_, iteration_ < actor_frozen_until_);
    const auto t2 = clock::now();
    total_steps_ += static_cast<std::int64_t>(L.n_global) * storage_.steps;

    IterationInfo info;
    info.iteration = iteration_;
    info.total_iterations = until_iteration;
    info.collect_s = std::chrono::duration<double>(t1 - t0).count();
    info.learn_s = std::chrono::duration<double>(t2 - t1).count();
    info.policy_s = policy_s;
    info.steps_per_s = static_cast<double>(L.n_global) * storage_.steps / (info.collect_s + info.learn_s);
    for (double x : ret_window) info.mean_return += x;
    for (double x : len_window) info.mean_episode_len += x;
    if (!ret_window.empty()) {
      info.mean_return /= static_cast<double>(ret_window.size());
      info.mean_episode_len /= static_cast<double>(len_window.size());
    }
    const double rewards_total = shards_ != nullptr ? shards_->sum(reward_sum)[0] : reward_sum[0][0];
    info.mean_step_reward = rewards_total / (static_cast<double>(L.n_global) * storage_.steps);
    info.update = stats;
    info.env_log = env_.take_log();
    info.total_steps = total_steps_;
    const double elapsed = std::chrono::duration<double>(clock::now() - run_start).count();
    const int done_here = iteration_ + 1 - first_iteration;
    info.eta_s = elapsed / done_here * (until_iteration - iteration_ - 1);
    if (on_iteration && root) on_iteration(info);
    if (root && !checkpoint_path.empty() && checkpoint_every > 0 && (iteration_ + 1) % checkpoint_every == 0) {
      ++iteration_;
      save(checkpoint_path);
      --iteration_;
    }
  }
  if (root && !checkpoint_path.empty()) save(checkpoint_path);
}

void OnPolicyRunner::save(const std::string& path) {
  torch::serialize::OutputArchive root;
  torch::serialize::OutputArchive model_ar, opt_ar, norm_ar, cnorm_ar;
  ppo_.model()->save(model_ar);
  ppo_.optimizer().save(opt_ar);
  ppo_.obs_normalizer()->save(norm_ar);
  ppo_.critic_normalizer()->save(cnorm_ar);
  root.write("model", model_ar);
  root.write("optimizer", opt_ar);
  root.write("obs_normalizer", norm_ar);
  root.write("critic_normalizer", cnorm_ar);
  root.write("iteration", c10::IValue(static_cast<int64_t>(iteration_)));
  root.write("total_steps", c10::IValue(static_cast<int64_t>(total_steps_)));
  root.write("learning_rate", c10::IValue(ppo_.learning_rate()));
  root.write("env_state", c10::IValue(env_.save_state()));
  root.write("torch_rng", at::detail::getDefaultCPUGenerator().get_state());
  const std::string tmp = path + ".tmp";
  root.save_to(tmp);
  std::filesystem::rename(tmp, path);
}

void OnPolicyRunner::load(const std::string& path) {
  if (!std::filesystem::exists(path)) {
    throw std::runtime_error("checkpoint not found: " + path);
  }
  torch::serialize::InputArchive root;
  root.load_from(path);
  torch::serialize::InputArchive model_ar, opt_ar, norm_ar, cnorm_ar;
  root.read("model", model_ar);
  root.read("optimizer", opt_ar);
  root.read("obs_normalizer", norm_ar);
  root.read("critic_normalizer", cnorm_ar);
  ppo_.model()->load(model_ar);
  ppo_.optimizer().load(opt_ar);
  ppo_.obs_normalizer()->load(norm_ar);
  ppo_.critic_normalizer()->load(cnorm_ar);
  c10::IValue v;
  root.read("iteration", v);
  iteration_ = static_cast<int>(v.toInt());
  root.read("total_steps", v);
  total_steps_ = v.toInt();
  root.read("learning_rate", v);
  ppo_.set_learning_rate(v.toDouble());
  root.read("env_state", v);
  env_.load_state(v.toStringRef());
  torch::Tensor rng;
  root.read("torch_rng", rng);
  at::Generator gen = at::detail::getDefaultCPUGenerator();
  gen.set_state(rng);
}

}  // namespace quadfx::train
