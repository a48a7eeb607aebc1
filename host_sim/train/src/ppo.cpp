#include "quadfx/train/ppo.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include <ATen/CPUGeneratorImpl.h>

namespace quadfx::train {

// ---------------------------------------------------------------------------------------------
RunningNormalizerImpl::RunningNormalizerImpl(int dim) {
  mean = register_buffer("mean", torch::zeros({dim}));
  var = register_buffer("var", torch::ones({dim}));
  count = register_buffer("count", torch::zeros({1}, torch::kFloat64));
}

void RunningNormalizerImpl::update(const torch::Tensor& x) {
  torch::NoGradGuard ng;
  const double n_b = static_cast<double>(x.size(0));
  if (n_b <= 0) return;
  const double n_a = count.item<double>();
  const auto x64 = x.to(torch::kFloat64);
  const auto mean_b = x64.mean(0);
  const auto var_b = x64.var(0, /*unbiased=*/false);
  const auto mean_a = mean.to(torch::kFloat64);
  const auto var_a = var.to(torch::kFloat64);
  const double n = n_a + n_b;
  const auto delta = mean_b - mean_a;
  const auto new_mean = mean_a + delta * (n_b / n);
  const auto m2 = var_a * n_a + var_b * n_b + delta * delta * (n_a * n_b / n);
  mean.copy_(new_mean.to(torch::kFloat32));
  var.copy_((m2 / n).to(torch::kFloat32));
  count.fill_(n);
}

torch::Tensor RunningNormalizerImpl::stddev() const {
  return var.sqrt().clamp_min(eps);
}

torch::Tensor RunningNormalizerImpl::normalize(const torch::Tensor& x) const {
  return (x - mean) / stddev();
}

// ---------------------------------------------------------------------------------------------
torch::nn::Sequential make_mlp(int in, const std::vector<int>& hidden, int out) {
  torch::nn::Sequential seq;
  int prev = in;
  for (int h : hidden) {
    seq->push_back(torch::nn::Linear(prev, h));
    seq->push_back(torch::nn::ELU());
    prev = h;
  }
  seq->push_back(torch::nn::Linear(prev, out));
  return seq;
}

ActorCriticImpl::ActorCriticImpl(int obs_dim, int critic_obs_dim, int act_dim,
                                 const std::vector<int>& actor_hidden,
                                 const std::vector<int>& critic_hidden, float init_std) {
  actor = register_module("actor", make_mlp(obs_dim, actor_hidden, act_dim));
  critic = register_module("critic", make_mlp(critic_obs_dim, critic_hidden, 1));
  log_std = register_parameter("log_std", torch::full({act_dim}, std::log(init_std)));
  // Small last actor layer: the first actions are close to zero, so a residual policy starts
  // as the reference controller.
  torch::NoGradGuard ng;
  auto last = actor->ptr<torch::nn::LinearImpl>(actor->size() - 1);
  last->weight.mul_(0.01);
  last->bias.zero_();
}

torch::Tensor gaussian_log_prob(const torch::Tensor& x, const torch::Tensor& mu, const torch::Tensor& std) {
  const auto z = (x - mu) / std;
  return (-0.5 * z * z - std.log() - 0.5 * std::log(2.0 * M_PI)).sum(-1);
}

torch::Tensor gaussian_entropy(const torch::Tensor& std) {
  return (0.5 + 0.5 * std::log(2.0 * M_PI) + std.log()).sum(-1);
}

torch::Tensor gaussian_kl(const torch::Tensor& mu_old, const torch::Tensor& std_old,
                          const torch::Tensor& mu, const torch::Tensor& std) {
  return (torch::log(std / std_old) +
          (std_old.pow(2) + (mu_old - mu).pow(2)) / (2.0 * std.pow(2)) - 0.5)
      .sum(-1);
}

// ---------------------------------------------------------------------------------------------
RolloutStorage::RolloutStorage(int t, int n, int obs_dim, int critic_obs_dim, int act_dim)
    : steps(t), envs(n) {
  obs = torch::zeros({t, n, obs_dim});
  critic_obs = torch::zeros({t, n, critic_obs_dim});
  actions = torch::zeros({t, n, act_dim});
  rewards = torch::zeros({t, n});
  dones = torch::zeros({t, n});
  values = torch::zeros({t, n});
  log_probs = torch::zeros({t, n});
  mu = torch::zeros({t, n, act_dim});
  sigma = torch::zeros({t, n, act_dim});
  returns = torch::zeros({t, n});
  advantages = torch::zeros({t, n});
  anchor_mu = torch::zeros({t, n, act_dim});
  anchor_w = torch::zeros({t, n});
  anchor_sigma = torch::ones({act_dim});
}

torch::Tensor AnchorPolicy::action_mean(const torch::Tensor& raw_obs) {
  torch::NoGradGuard ng;
  auto n = (raw_obs - obs_mean) / obs_std;
  if (obs_clip > 0) n = n.clamp(-obs_clip, obs_clip);
  return actor->forward(n);
}

void RolloutStorage::compute_returns(const torch::Tensor& last_values, float gamma, float lambda) {
  torch::NoGradGuard ng;
  auto adv = torch::zeros({envs});
  for (int t = steps - 1; t >= 0; --t) {
    const auto next_values = (t == steps - 1) ? last_values : values[t + 1];
    const auto not_done = 1.0 - dones[t];
    const auto delta = rewards[t] + not_done * gamma * next_values - values[t];
    adv = delta + not_done * gamma * lambda * adv;
    returns[t].copy_(adv + values[t]);
  }
  advantages = returns - values;
  advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8);
}

// ---------------------------------------------------------------------------------------------
Ppo::Ppo(int obs_dim, int critic_obs_dim, int act_dim, const PpoConfig& cfg)
    : cfg_(cfg),
      model_(obs_dim, critic_obs_dim, act_dim, cfg.actor_hidden, cfg.critic_hidden, cfg.init_std),
      obs_norm_(obs_dim),
      critic_norm_(critic_obs_dim),
      lr_(cfg.learning_rate) {
  optimizer_ = std::make_unique<torch::optim::Adam>(model_->parameters(),
                                                    torch::optim::AdamOptions(cfg.learning_rate));
  if (cfg.mirror_coef > 0.0f) {
    if (static_cast<int>(cfg.mirror_obs_source.size()) != obs_dim ||
        static_cast<int>(cfg.mirror_obs_sign.size()) != obs_dim ||
        static_cast<int>(cfg.mirror_act_source.size()) != act_dim ||
        static_cast<int>(cfg.mirror_act_sign.size()) != act_dim) {
      throw std::invalid_argument("Ppo: mirror_coef > 0 needs observation and action mirror maps of the model's sizes");
    }
    auto longs = [](const std::vector<std::int64_t>& v) { return torch::tensor(v, torch::kLong); };
    auto floats = [](const std::vector<float>& v) { return torch::tensor(v, torch::kFloat); };
    mirror_obs_src_ = longs(cfg.mirror_obs_source);
    mirror_obs_sign_ = floats(cfg.mirror_obs_sign);
    mirror_act_src_ = longs(cfg.mirror_act_source);
    mirror_act_sign_ = floats(cfg.mirror_act_sign);
  }
}

torch::Tensor Ppo::mirror_loss(const torch::Tensor& norm_obs, const torch::Tensor& mu) {
  // Back to raw units (the normaliser is affine), mirror, normalise again: the maps are defined
  // on physical quantities, the statistics need not be symmetric.
  torch::Tensor mirrored;
  {
    torch::NoGradGuard ng;
    const auto raw = cfg_.normalize_obs ? norm_obs * obs_norm_->stddev() + obs_norm_->mean : norm_obs;
    mirrored = norm_obs_stats(raw.index_select(1, mirror_obs_src_) * mirror_obs_sign_);
  }
  const auto mu_of_mirror = model_->action_mean(mirrored);
  const auto mirror_of_mu = mu.index_select(1, mirror_act_src_) * mirror_act_sign_;
  return (mu_of_mirror - mirror_of_mu).pow(2).sum(-1).mean();
}

void Ppo::set_learning_rate(double lr) {
  lr_ = lr;
  for (auto& group : optimizer_->param_groups()) {
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
  }
}

torch::Tensor Ppo::norm_obs(const torch::Tensor& obs, bool update) {
  if (!cfg_.normalize_obs) return obs;
  if (update) obs_norm_->update(obs);
  auto n = obs_norm_->normalize(obs);
  return cfg_.obs_clip > 0 ? n.clamp(-cfg_.obs_clip, cfg_.obs_clip) : n;
}

torch::Tensor Ppo::norm_obs_stats(const torch::Tensor& obs) const {
  if (!cfg_.normalize_obs) return obs;
  auto n = obs_norm_->normalize(obs);
  return cfg_.obs_clip > 0 ? n.clamp(-cfg_.obs_clip, cfg_.obs_clip) : n;
}

torch::Tensor Ppo::norm_critic_obs(const torch::Tensor& obs, bool update) {
  if (!cfg_.normalize_obs) return obs;
  if (update) critic_norm_->update(obs);
  auto n = critic_norm_->normalize(obs);
  return cfg_.obs_clip > 0 ? n.clamp(-cfg_.obs_clip, cfg_.obs_clip) : n;
}

UpdateStats Ppo::update(RolloutStorage& s, bool actor_frozen) {
  using clock = std::chrono::steady_clock;
  auto seconds_since = [](clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); };
  const int64_t batch = static_cast<int64_t>(s.steps) * s.envs;
  const int64_t mb = batch / cfg_.minibatches;
  auto obs = s.obs.reshape({batch, -1});
  auto cobs = s.critic_obs.reshape({batch, -1});
  auto actions = s.actions.reshape({batch, -1});
  auto old_logp = s.log_probs.reshape({batch});
  auto old_values = s.values.reshape({batch});
  auto returns = s.returns.reshape({batch});
  auto adv = s.advantages.reshape({batch});
  auto old_mu = s.mu.reshape({batch, -1});
  auto old_sigma = s.sigma.reshape({batch, -1});
  auto anchor_mu = s.anchor_mu.reshape({batch, -1});
  auto anchor_w = s.anchor_w.reshape({batch});
  const bool anchored = cfg_.anchor_coef > 0.0f && anchor_w.sum().item<double>() > 0.0;
  const bool mirrored = cfg_.mirror_coef > 0.0f && !actor_frozen;

  UpdateStats st;
  int n_updates = 0;
  for (int epoch = 0; epoch < cfg_.epochs; ++epoch) {
    const auto perm = torch::randperm(batch, torch::kLong);
    for (int m = 0; m < cfg_.minibatches; ++m) {
      auto t = clock::now();
      const auto idx = perm.slice(0, m * mb, (m + 1) * mb);
      const auto o = obs.index_select(0, idx);
      const auto co = cobs.index_select(0, idx);
      const auto a = actions.index_select(0, idx);
      const auto mu = model_->action_mean(o);
      const auto sigma = model_->action_std().expand_as(mu);
      const auto logp = gaussian_log_prob(a, mu, sigma);
      const auto value = model_->value(co).squeeze(-1);
      const auto entropy = gaussian_entropy(sigma).mean();
      st.forward_s += seconds_since(t);

      t = clock::now();
      double kl_mean = 0.0;
      {
        torch::NoGradGuard ng;
        kl_mean = gaussian_kl(old_mu.index_select(0, idx), old_sigma.index_select(0, idx), mu, sigma)
                      .mean()
                      .item<double>();
      }
      if (cfg_.desired_kl > 0 && !actor_frozen) {
        if (kl_mean > 2.0 * cfg_.desired_kl) {
          set_learning_rate(std::max<double>(cfg_.lr_min, lr_ / 1.5));
        } else if (kl_mean < 0.5 * cfg_.desired_kl && kl_mean > 0.0) {
          set_learning_rate(std::min<double>(cfg_.lr_max, lr_ * 1.5));
        }
      }
      st.kl_s += seconds_since(t);

      t = clock::now();
      const auto adv_b = adv.index_select(0, idx);
      const auto ratio = torch::exp(logp - old_logp.index_select(0, idx));
      const auto surr = -adv_b * ratio;
      const auto surr_clipped = -adv_b * ratio.clamp(1.0 - cfg_.clip, 1.0 + cfg_.clip);
      const auto surrogate_loss = torch::max(surr, surr_clipped).mean();

      const auto ov = old_values.index_select(0, idx);
      const auto ret = returns.index_select(0, idx);
      const auto v_clipped = ov + (value - ov).clamp(-cfg_.clip, cfg_.clip);
      const auto value_loss = torch::max((value - ret).pow(2), (v_clipped - ret).pow(2)).mean();

      auto loss = actor_frozen ? cfg_.value_loss_coef * value_loss
                               : surrogate_loss + cfg_.value_loss_coef * value_loss - cfg_.entropy_coef * entropy;
      if (anchored && !actor_frozen) {
        // KL(anchor || actor) at the anchor's std, on the anchored samples only.
        const auto w = anchor_w.index_select(0, idx);
        const auto d = (mu - anchor_mu.index_select(0, idx)) / s.anchor_sigma;
        const auto anchor_loss = (w * (0.5 * d * d).sum(-1)).sum() / w.sum().clamp_min(1.0);
        loss = loss + cfg_.anchor_coef * anchor_loss;
        st.anchor_loss += anchor_loss.item<double>();
      }
      if (mirrored) {
        const auto ml = mirror_loss(o, mu);
        loss = loss + cfg_.mirror_coef * ml;
        st.mirror_loss += ml.item<double>();
      }
      st.forward_s += seconds_since(t);

      t = clock::now();
      optimizer_->zero_grad();
      loss.backward();
      st.backward_s += seconds_since(t);
      t = clock::now();
      torch::nn::utils::clip_grad_norm_(model_->parameters(), cfg_.max_grad_norm);
      optimizer_->step();
      st.optimizer_s += seconds_since(t);

      st.value_loss += value_loss.item<double>();
      st.surrogate_loss += surrogate_loss.item<double>();
      st.entropy += entropy.item<double>();
      st.kl += kl_mean;
      ++n_updates;
    }
  }
  if (n_updates > 0) {
    st.value_loss /= n_updates;
    st.surrogate_loss /= n_updates;
    st.entropy /= n_updates;
    st.kl /= n_updates;
    st.anchor_loss /= n_updates;
    st.mirror_loss /= n_updates;
  }
  st.learning_rate = lr_;
  return st;
}

// ---------------------------------------------------------------------------------------------
OnPolicyRunner::OnPolicyRunner(VecEnv& env, const PpoConfig& cfg, std::uint64_t seed)
    : env_(env),
      ppo_(env.obs_dim(), env.critic_obs_dim(), env.act_dim(), cfg),
      storage_(cfg.steps_per_env, env.num_envs(), env.obs_dim(), env.critic_obs_dim(), env.act_dim()) {
  torch::manual_seed(seed);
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

  for (; iteration_ < until_iteration; ++iteration_) {
    const auto t0 = clock::now();
    env_.on_iteration(iteration_);
    storage_.clear();
    double reward_sum = 0.0;
    double policy_s = 0.0;
    {
      torch::NoGradGuard ng;
      for (int t = 0; t < storage_.steps; ++t) {
        const auto tp = clock::now();
        const auto obs_raw = torch::from_blob(obs_.data(), {n, od}).clone();
        const auto cobs_raw = torch::from_blob(critic_obs_.data(), {n, cd}).clone();
        const auto o = ppo_.norm_obs(obs_raw, true);
        const auto co = ppo_.norm_critic_obs(cobs_raw, true);
        const auto mu = ppo_.model()->action_mean(o);
        const auto sigma = ppo_.model()->action_std().expand_as(mu);
        const auto a = mu + sigma * torch::randn_like(mu);
        const auto v = ppo_.model()->value(co).squeeze(-1);
        storage_.obs[t].copy_(o);
        storage_.critic_obs[t].copy_(co);
        storage_.actions[t].copy_(a);
        storage_.values[t].copy_(v);
        storage_.log_probs[t].copy_(gaussian_log_prob(a, mu, sigma));
        storage_.mu[t].copy_(mu);
        storage_.sigma[t].copy_(sigma);
        if (anchor_.defined()) {
          if (t == 0) storage_.anchor_sigma = anchor_.action_std;
          storage_.anchor_mu[t].copy_(anchor_.action_mean(obs_raw));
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
          reward_sum += rewards_[i];
          ep_return_[i] += rewards_[i];
          ep_len_[i] += 1;
          if (dones_[i]) {
            ret_window.push_back(ep_return_[i]);
            len_window.push_back(ep_len_[i]);
            if (ret_window.size() > 200) {
              ret_window.pop_front();
              len_window.pop_front();
            }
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
      const auto last_v = ppo_.model()->value(ppo_.norm_critic_obs(cobs_raw, false)).squeeze(-1);
      storage_.compute_returns(last_v, gamma, ppo_.config().lambda);
    }
    const auto t1 = clock::now();
    const auto stats = ppo_.update(storage_, iteration_ < actor_frozen_until_);
    const auto t2 = clock::now();
    total_steps_ += static_cast<std::int64_t>(n) * storage_.steps;

    IterationInfo info;
    info.iteration = iteration_;
    info.total_iterations = until_iteration;
    info.collect_s = std::chrono::duration<double>(t1 - t0).count();
    info.learn_s = std::chrono::duration<double>(t2 - t1).count();
    info.policy_s = policy_s;
    info.steps_per_s = static_cast<double>(n) * storage_.steps / (info.collect_s + info.learn_s);
    for (double x : ret_window) info.mean_return += x;
    for (double x : len_window) info.mean_episode_len += x;
    if (!ret_window.empty()) {
      info.mean_return /= static_cast<double>(ret_window.size());
      info.mean_episode_len /= static_cast<double>(len_window.size());
    }
    info.mean_step_reward = reward_sum / (static_cast<double>(n) * storage_.steps);
    info.update = stats;
    info.env_log = env_.take_log();
    info.total_steps = total_steps_;
    const double elapsed = std::chrono::duration<double>(clock::now() - run_start).count();
    const int done_here = iteration_ + 1 - first_iteration;
    info.eta_s = elapsed / done_here * (until_iteration - iteration_ - 1);
    if (on_iteration) on_iteration(info);
    if (!checkpoint_path.empty() && checkpoint_every > 0 && (iteration_ + 1) % checkpoint_every == 0) {
      ++iteration_;
      save(checkpoint_path);
      --iteration_;
    }
  }
  if (!checkpoint_path.empty()) save(checkpoint_path);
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
