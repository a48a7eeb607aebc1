// Rollouts for the estimator and their input statistics (estimator_data.hpp). LibTorch.
#include "estimator_data.hpp"

#include <chrono>

#include "quadfx/fw/observation.hpp"
#include "quadfx/train/sharded_gradient.hpp"

namespace quadfx::train {

EstimatorData collect_estimator_data(OnPolicyRunner& runner, LocomotionEnv& env, const ShardLayout& L, int steps,
                                     std::mt19937_64& rng, float low_share, float switch_every_s, CollectTimes& times) {
  using clock = std::chrono::steady_clock;
  const int n = env.num_envs(), n_run = L.n_global, first = L.env_begin;
  const int w = fw::kEstimatorInputSize;
  std::vector<float> obs(static_cast<size_t>(n) * env.obs_dim()), cobs(static_cast<size_t>(n) * env.critic_obs_dim()),
      rew(n), act(static_cast<size_t>(n) * env.act_dim());
  std::vector<std::uint8_t> d(n), to(n);
  std::uniform_real_distribution<float> U(0.0f, 1.0f);
  auto pick_floor = [&](int g) {  // env g of the run: drawn in every process, set where it lives
    const bool multiply = U(rng) < 0.75f;
    const auto mode = multiply ? sim::CombineMode::Multiply : sim::CombineMode::Average;
    const bool slippery = multiply && U(rng) < low_share;
    const float lo = multiply ? 0.05f : 0.525f, hi = slippery ? 0.5f : 1.25f;
    const float mu_eff = lo + (hi - lo) * U(rng);
    if (g >= first && g < first + n) env.set_floor(g - first, mode, LocomotionEnv::ground_mu_for_effective(mode, mu_eff));
  };
  for (int g = 0; g < n_run; ++g) pick_floor(g);
  env.reset_all(obs.data(), cobs.data());
  std::exponential_distribution<float> gap(1.0f / (switch_every_s * static_cast<float>(fw::Rates::kPolicyHz)));
  std::vector<int> next_switch(static_cast<size_t>(n_run));
  for (int g = 0; g < n_run; ++g) next_switch[g] = 1 + static_cast<int>(gap(rng));
  auto x = torch::zeros({n, steps, w});
  auto mu = torch::zeros({n, steps});
  auto mask = torch::ones({n, steps});
  auto after_switch = torch::zeros({n, steps});
  auto xa = x.accessor<float, 3>();
  auto ma = mu.accessor<float, 2>();
  auto ka = mask.accessor<float, 2>();
  auto sa = after_switch.accessor<float, 2>();
  const int window = static_cast<int>(kSwitchWindowS * fw::Rates::kPolicyHz);
  std::vector<int> last_switch(static_cast<size_t>(n_run), -window - 1);
  std::vector<bool> dead(n, false);
  auto actor = [&](const torch::Tensor& o) { return runner.act_inference(o); };
  for (int t = 0; t < steps; ++t) {
    auto t0 = clock::now();
    for (int i = 0; i < n; ++i) {
      const float* in = env.estimator_input(i);
      for (int k = 0; k < w; ++k) xa[i][t][k] = in[k];
      ma[i][t] = env.effective_mu(i);
      if (dead[i]) ka[i][t] = 0.0f;
      if (t - last_switch[first + i] <= window) sa[i][t] = 1.0f;
    }
    auto t1 = clock::now();
    const auto o = torch::from_blob(obs.data(), {n, env.obs_dim()}).clone();
    const auto a = per_shard_rows(L, o, actor).contiguous();
    std::copy(a.data_ptr<float>(), a.data_ptr<float>() + act.size(), act.begin());
    auto t2 = clock::now();
    env.step(act.data(), obs.data(), cobs.data(), rew.data(), d.data(), to.data());
    for (int i = 0; i < n; ++i) {
      if (d[i]) dead[i] = true;  // the env was reset: the rest of its stream is another episode
    }
    for (int g = 0; g < n_run; ++g) {
      if (t >= next_switch[g]) {
        pick_floor(g);
        last_switch[g] = t + 1;  // sample t + 1 is the first on the new floor
        next_switch[g] = t + 1 + static_cast<int>(gap(rng));
      }
    }
    const auto t3 = clock::now();
    times.policy_s += std::chrono::duration<double>(t2 - t1).count();
    times.env_s += std::chrono::duration<double>((t1 - t0) + (t3 - t2)).count();
  }
  return {x, mu, mask, after_switch};
}

std::pair<torch::Tensor, torch::Tensor> input_moments(const std::vector<EstimatorData>& rounds, const ShardLayout& L,
                                                      const ShardGroup* group) {
  const int w = fw::kEstimatorInputSize;
  if (L.shards == 1) {
    std::vector<torch::Tensor> rows;
    for (const EstimatorData& d : rounds) rows.push_back(d.x.reshape({-1, w}));
    const auto all = torch::cat(rows, 0);
    return {all.mean(0), all.std(0)};
  }
  // Per local shard: the sample count and per-input sums (then squared deviations) in double.
  auto shard_rows = [&](const EstimatorData& d, int l) {
    return d.x.slice(0, static_cast<std::int64_t>(l) * L.shard_size, static_cast<std::int64_t>(l + 1) * L.shard_size)
        .reshape({-1, w})
        .to(torch::kDouble);
  };
  auto to_vector = [](const torch::Tensor& t) {
    const auto c = t.contiguous();
    return std::vector<double>(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
  };
  std::vector<std::vector<double>> part(static_cast<size_t>(L.local_shards), std::vector<double>(w + 1, 0.0));
  for (int l = 0; l < L.local_shards; ++l) {
    auto sum = torch::zeros({w}, torch::kDouble);
    for (const EstimatorData& d : rounds) {
      const auto x = shard_rows(d, l);
      sum += x.sum(0);
      part[static_cast<size_t>(l)][w] += static_cast<double>(x.size(0));
    }
    const auto v = to_vector(sum);
    std::copy(v.begin(), v.end(), part[static_cast<size_t>(l)].begin());
  }
  const std::vector<double> total = group->sum(part);
  const double count = total[w];
  const auto mean = torch::from_blob(const_cast<double*>(total.data()), {w}, torch::kDouble).clone() / count;
  std::vector<std::vector<double>> dev(static_cast<size_t>(L.local_shards));
  for (int l = 0; l < L.local_shards; ++l) {
    auto sq = torch::zeros({w}, torch::kDouble);
    for (const EstimatorData& d : rounds) sq += (shard_rows(d, l) - mean).pow(2).sum(0);
    dev[static_cast<size_t>(l)] = to_vector(sq);
  }
  const std::vector<double> sq = group->sum(dev);
  const auto var = torch::from_blob(const_cast<double*>(sq.data()), {w}, torch::kDouble).clone() / (count - 1.0);
  return {mean.to(torch::kFloat), var.sqrt().to(torch::kFloat)};
}

}  // namespace quadfx::train
