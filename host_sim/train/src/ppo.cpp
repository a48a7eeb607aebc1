#include "quadfx/train/ppo.hpp"
#include "quadfx/train/sharded_gradient.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <exception>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <ATen/CPUGeneratorImpl.h>

namespace quadfx::train {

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

void RolloutStorage::compute_returns(const torch::Tensor& last_values, float gamma, float lambda,
                                     const ShardGroup* shards) {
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
  if (shards == nullptr || shards->shards() == 1) {
    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8);
    return;
  }
  // The run's mean and (unbiased) std from per-shard sums, added in shard order.
  const int local = shards->local_shards();
  const int64_t cols = envs / local;
  auto shard_sums = [&](const std::function<double(const torch::Tensor&)>& f) {
    std::vector<std::vector<double>> part(static_cast<size_t>(local));
    for (int l = 0; l < local; ++l) {
      part[static_cast<size_t>(l)] = {f(advantages.slice(1, l * cols, (l + 1) * cols).to(torch::kFloat64))};
    }
    return shards->sum(part)[0];
  };
  const double n = static_cast<double>(steps) * static_cast<double>(cols) * static_cast<double>(shards->shards());
  const double mean = shard_sums([](const torch::Tensor& a) { return a.sum().item<double>(); }) / n;
  const double m2 = shard_sums([mean](const torch::Tensor& a) { return (a - mean).pow(2).sum().item<double>(); });
  const double std = std::sqrt(m2 / std::max(1.0, n - 1.0));
  advantages = (advantages - mean) / (std + 1e-8);
}

// ---------------------------------------------------------------------------------------------
Ppo::Ppo(int obs_dim, int critic_obs_dim, int act_dim, const PpoConfig& cfg)
    : cfg_(cfg),
      model_(obs_dim, critic_obs_dim, act_dim, cfg.actor_hidden, cfg.critic_hidden, cfg.init_std),
      obs_norm_(obs_dim),
      critic_norm_(critic_obs_dim),
      lr_(cfg.learning_rate),
      obs_dim_(obs_dim),
      critic_obs_dim_(critic_obs_dim),
      act_dim_(act_dim) {
  if (cfg.learner_threads < 1) throw std::invalid_argument("Ppo: learner_threads must be at least 1");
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
  return mirror_loss(model_, norm_obs, mu);
}

torch::Tensor Ppo::mirror_loss(ActorCritic& net, const torch::Tensor& norm_obs, const torch::Tensor& mu) {
  // Back to raw units (the normaliser is affine), mirror, normalise again: the maps are defined
  // on physical quantities, the statistics need not be symmetric.
  torch::Tensor mirrored;
  {
    torch::NoGradGuard ng;
    const auto raw = cfg_.normalize_obs ? norm_obs * obs_norm_->stddev() + obs_norm_->mean : norm_obs;
    mirrored = norm_obs_stats(raw.index_select(1, mirror_obs_src_) * mirror_obs_sign_);
  }
  const auto mu_of_mirror = net->action_mean(mirrored);
  const auto mirror_of_mu = mu.index_select(1, mirror_act_src_) * mirror_act_sign_;
  return (mu_of_mirror - mirror_of_mu).pow(2).sum(-1).mean();
}

void Ppo::sync_learner_copies() {
  if (learner_nets_.empty()) learner_nets_.push_back(model_);
  if (static_cast<int>(learner_nets_.size()) < cfg_.learner_threads) {
    // The copies' initial weights (overwritten below) are drawn from LibTorch's generator: its
    // state is put back, so the rest of the run draws what it draws with one thread.
    at::Generator gen = at::detail::getDefaultCPUGenerator();
    at::Tensor state;
    {
      std::lock_guard<std::mutex> lock(gen.mutex());
      state = gen.get_state();
    }
    while (static_cast<int>(learner_nets_.size()) < cfg_.learner_threads) {
      learner_nets_.emplace_back(obs_dim_, critic_obs_dim_, act_dim_, cfg_.actor_hidden, cfg_.critic_hidden, cfg_.init_std);
    }
    std::lock_guard<std::mutex> lock(gen.mutex());
    gen.set_state(state);
  }
  torch::NoGradGuard ng;
  const auto master = model_->parameters();
  for (size_t t = 1; t < learner_nets_.size(); ++t) {
    auto copy = learner_nets_[t]->parameters();
    for (size_t k = 0; k < master.size(); ++k) copy[k].copy_(master[k]);
  }
}

namespace {

/// f(l, t) for every local shard l, on `threads` threads: shard l on thread t = l mod threads,
/// each thread its shards in order (thread 0 is this one). The first exception is rethrown.
template <class F>
void for_each_local_shard(int local, int threads, F&& f) {
  if (threads <= 1) {
    for (int l = 0; l < local; ++l) f(l, 0);
    return;
  }
  std::vector<std::exception_ptr> errors(static_cast<size_t>(threads));
  auto run = [&](int t) {
    try {
      for (int l = t; l < local; l += threads) f(l, t);
    } catch (...) {
      errors[static_cast<size_t>(t)] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(run, t);
  run(0);
  for (auto& th : pool) th.join();
  for (const auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace

void Ppo::set_learning_rate(double lr) {
  lr_ = lr;
  for (auto& group : optimizer_->param_groups()) {
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
  }
}

torch::Tensor Ppo::norm_obs(const torch::Tensor& obs, bool update) {
  if (!cfg_.normalize_obs) return obs;
  if (update) obs_norm_->update(obs, shards_);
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
  if (update) critic_norm_->update(obs, shards_);
  auto n = critic_norm_->normalize(obs);
  return cfg_.obs_clip > 0 ? n.clamp(-cfg_.obs_clip, cfg_.obs_clip) : n;
}

UpdateStats Ppo::update(RolloutStorage& s, bool actor_frozen) {
  using clock = std::chrono::steady_clock;
  auto seconds_since = [](clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); };
  // Minibatches are drawn from the samples of the whole run (every shard's envs); each shard
  // computes the loss terms of its members and the terms are added in shard order.
  const ShardLayout lay = shard_layout(s.envs, shards_);
  const bool sharded = lay.shards > 1;
  const int local = lay.local_shards;
  const int64_t batch = static_cast<int64_t>(s.steps) * lay.n_global;
  const int64_t mb = batch / cfg_.minibatches;
  const int64_t local_batch = static_cast<int64_t>(s.steps) * s.envs;
  auto obs = s.obs.reshape({local_batch, -1});
  auto cobs = s.critic_obs.reshape({local_batch, -1});
  auto actions = s.actions.reshape({local_batch, -1});
  auto old_logp = s.log_probs.reshape({local_batch});
  auto old_values = s.values.reshape({local_batch});
  auto returns = s.returns.reshape({local_batch});
  auto adv = s.advantages.reshape({local_batch});
  auto old_mu = s.mu.reshape({local_batch, -1});
  auto old_sigma = s.sigma.reshape({local_batch, -1});
  auto anchor_mu = s.anchor_mu.reshape({local_batch, -1});
  auto anchor_w = s.anchor_w.reshape({local_batch});
  bool anchored = cfg_.anchor_coef > 0.0f;
  if (anchored && sharded) {
    std::vector<std::vector<double>> w(static_cast<size_t>(local));
    for (int l = 0; l < local; ++l) {
      w[static_cast<size_t>(l)] = {s.anchor_w.slice(1, l * lay.shard_size, (l + 1) * lay.shard_size).sum().item<double>()};
    }
    anchored = shards_->sum(w)[0] > 0.0;
  } else if (anchored) {
    anchored = anchor_w.sum().item<double>() > 0.0;
  }
  const bool mirrored = cfg_.mirror_coef > 0.0f && !actor_frozen;
  const auto params = model_->parameters();
  // Parameters the loss reaches (the actor and its std not while it is frozen): the others keep
  // no gradient, as with one shard, so that the optimiser leaves them alone.
  std::vector<bool> trained;
  for (const auto& item : model_->named_parameters()) {
    const bool actor_part = item.key().rfind("actor.", 0) == 0 || item.key() == "log_std";
    trained.push_back(!(actor_frozen && actor_part));
  }
  std::unique_ptr<ShardedGradient> grad;
  if (sharded) grad = std::make_unique<ShardedGradient>(params, local);
  // Learner threads: whole shards each, on their own copy of the network (bit for bit the
  // shards one after the other). More threads than local shards would idle.
  const int threads = std::min(cfg_.learner_threads, local);
  auto net = [&](int t) -> ActorCritic& { return threads > 1 ? learner_nets_[static_cast<size_t>(t)] : model_; };
  // Per thread: forward / backward / KL seconds; the update reports thread 0's (this one's),
  // which the shards' equal sizes make the phases' wall time.
  struct Times {
    double forward = 0, backward = 0, kl = 0;
  };
  std::vector<Times> times(static_cast<size_t>(threads));

  UpdateStats st;
  // Per local shard: value, surrogate, entropy, anchor, mirror loss sums (weighted by the
  // shard's share of each minibatch; one shard: the minibatch means).
  std::vector<std::vector<double>> part(static_cast<size_t>(local), std::vector<double>(5, 0.0));
  int n_updates = 0;
  for (int epoch = 0; epoch < cfg_.epochs; ++epoch) {
    const auto perm = torch::randperm(batch, torch::kLong);
    for (int m = 0; m < cfg_.minibatches; ++m) {
      const auto idx_run = perm.slice(0, m * mb, (m + 1) * mb);
      struct Shard {
        torch::Tensor idx, o, mu, sigma, logp, value, entropy;
        int64_t count = 0;
      };
      std::vector<Shard> sh(static_cast<size_t>(local));
      std::vector<std::vector<double>> pre(static_cast<size_t>(local), std::vector<double>(3, 0.0));
      if (threads > 1) sync_learner_copies();  // the copies take the network of this minibatch
      for_each_local_shard(local, threads, [&](int l, int th) {
        auto t = clock::now();
        ActorCritic& model = net(th);
        Shard& x = sh[static_cast<size_t>(l)];
        if (sharded) {  // the minibatch's samples of this shard's envs, as rows of this storage
          const int64_t b = lay.env_begin + l * lay.shard_size;
          const auto env = idx_run.remainder(lay.n_global), step = idx_run.div(lay.n_global, "floor");
          const auto in = (env >= b) & (env < b + lay.shard_size);
          x.idx = step.masked_select(in) * s.envs + (env.masked_select(in) - lay.env_begin);
        } else {
          x.idx = idx_run;
        }
        x.count = x.idx.size(0);
        if (x.count == 0) return;
        x.o = obs.index_select(0, x.idx);
        const auto co = cobs.index_select(0, x.idx);
        const auto a = actions.index_select(0, x.idx);
        x.mu = model->action_mean(x.o);
        x.sigma = model->action_std().expand_as(x.mu);
        x.logp = gaussian_log_prob(a, x.mu, x.sigma);
        x.value = model->value(co).squeeze(-1);
        x.entropy = gaussian_entropy(x.sigma).mean();
        const auto t_kl = clock::now();
        {
          torch::NoGradGuard ng;
          const double kl = gaussian_kl(old_mu.index_select(0, x.idx), old_sigma.index_select(0, x.idx), x.mu, x.sigma)
                                .mean()
                                .item<double>();
          pre[static_cast<size_t>(l)] = {static_cast<double>(x.count), kl * static_cast<double>(x.count),
                                         anchored ? anchor_w.index_select(0, x.idx).sum().item<double>() : 0.0};
        }
        Times& tm = times[static_cast<size_t>(th)];
        tm.kl += std::chrono::duration<double>(clock::now() - t_kl).count();
        tm.forward += std::chrono::duration<double>(t_kl - t).count();  // the KL's time is not forward time
      });

      auto t = clock::now();
      // The minibatch's KL and anchor weight over the whole run (one shard: its own).
      const std::vector<double> run = sharded ? shards_->sum(pre) : pre[0];
      const double kl_mean = run[1] / static_cast<double>(mb);
      const double anchor_w_sum = std::max(1.0, run[2]);
      if (cfg_.desired_kl > 0 && !actor_frozen) {
        if (kl_mean > 2.0 * cfg_.desired_kl) {
          set_learning_rate(std::max<double>(cfg_.lr_min, lr_ / 1.5));
        } else if (kl_mean < 0.5 * cfg_.desired_kl && kl_mean > 0.0) {
          set_learning_rate(std::min<double>(cfg_.lr_max, lr_ * 1.5));
        }
      }
      st.kl_s += seconds_since(t);

      for_each_local_shard(local, threads, [&](int l, int th) {
        ActorCritic& model = net(th);
        Times& tm = times[static_cast<size_t>(th)];
        Shard& x = sh[static_cast<size_t>(l)];
        auto& pl = part[static_cast<size_t>(l)];
        auto t0 = clock::now();
        // The shard's share of the minibatch: its means weighted by it add up to the
        // minibatch's means (1 with one shard, which leaves the arithmetic untouched).
        const double share = static_cast<double>(x.count) / static_cast<double>(mb);
        torch::Tensor loss;
        if (x.count > 0) {
          const auto adv_b = adv.index_select(0, x.idx);
          const auto ratio = torch::exp(x.logp - old_logp.index_select(0, x.idx));
          const auto surr = -adv_b * ratio;
          const auto surr_clipped = -adv_b * ratio.clamp(1.0 - cfg_.clip, 1.0 + cfg_.clip);
          const auto surrogate_loss = torch::max(surr, surr_clipped).mean();

          const auto ov = old_values.index_select(0, x.idx);
          const auto ret = returns.index_select(0, x.idx);
          const auto v_clipped = ov + (x.value - ov).clamp(-cfg_.clip, cfg_.clip);
          const auto value_loss = torch::max((x.value - ret).pow(2), (v_clipped - ret).pow(2)).mean();

          loss = actor_frozen ? cfg_.value_loss_coef * value_loss
                              : surrogate_loss + cfg_.value_loss_coef * value_loss - cfg_.entropy_coef * x.entropy;
          if (sharded) loss = loss * share;
          if (anchored && !actor_frozen) {
            // KL(anchor || actor) at the anchor's std, on the anchored samples only.
            const auto w = anchor_w.index_select(0, x.idx);
            const auto d = (x.mu - anchor_mu.index_select(0, x.idx)) / s.anchor_sigma;
            const auto anchor_loss = (w * (0.5 * d * d).sum(-1)).sum() / anchor_w_sum;
            loss = loss + cfg_.anchor_coef * anchor_loss;
            pl[3] += anchor_loss.item<double>();
          }
          if (mirrored) {
            const auto ml = mirror_loss(model, x.o, x.mu);
            loss = loss + (sharded ? cfg_.mirror_coef * share : cfg_.mirror_coef) * ml;
            pl[4] += ml.item<double>() * share;
          }
          pl[0] += value_loss.item<double>() * share;
          pl[1] += surrogate_loss.item<double>() * share;
          pl[2] += x.entropy.item<double>() * share;
        }
        const auto t1 = clock::now();
        tm.forward += std::chrono::duration<double>(t1 - t0).count();

        if (threads > 1) {
          model->zero_grad();  // a copy's gradient only reaches the reduction (keep)
        } else {
          optimizer_->zero_grad();
        }
        if (loss.defined()) loss.backward();
        if (sharded) grad->keep(l, model->parameters());  // this shard's gradient
        tm.backward += std::chrono::duration<double>(clock::now() - t1).count();
      });
      t = clock::now();
      if (sharded) grad->reduce(*shards_, trained);  // the run's gradient: the shards' added in shard order
      torch::nn::utils::clip_grad_norm_(model_->parameters(), cfg_.max_grad_norm);
      optimizer_->step();
      st.optimizer_s += seconds_since(t);
      st.kl += kl_mean;
      ++n_updates;
    }
  }
  st.forward_s = times[0].forward;
  st.backward_s = times[0].backward;
  st.kl_s += times[0].kl;
  const std::vector<double> sums = sharded ? shards_->sum(part) : part[0];
  if (n_updates > 0) {
    st.value_loss = sums[0] / n_updates;
    st.surrogate_loss = sums[1] / n_updates;
    st.entropy = sums[2] / n_updates;
    st.kl /= n_updates;
    st.anchor_loss = sums[3] / n_updates;
    st.mirror_loss = sums[4] / n_updates;
  }
  st.learning_rate = lr_;
  return st;
}

}  // namespace quadfx::train
