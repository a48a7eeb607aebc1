// The running mean / variance of the observations (RunningNormalizer, ppo.hpp): parallel
// Welford merges of batch statistics, per shard in shard order when the run has several.
#include <vector>

#include "quadfx/train/ppo.hpp"

namespace quadfx::train {

RunningNormalizerImpl::RunningNormalizerImpl(int dim) {
  mean = register_buffer("mean", torch::zeros({dim}));
  var = register_buffer("var", torch::ones({dim}));
  count = register_buffer("count", torch::zeros({1}, torch::kFloat64));
}

void RunningNormalizerImpl::update(const torch::Tensor& x) {
  torch::NoGradGuard ng;
  const double n_b = static_cast<double>(x.size(0));
  if (n_b <= 0) return;
  const auto x64 = x.to(torch::kFloat64);
  merge(n_b, x64.mean(0), x64.var(0, /*unbiased=*/false));
}

void RunningNormalizerImpl::merge(double n_b, const torch::Tensor& mean_b, const torch::Tensor& var_b) {
  torch::NoGradGuard ng;
  const double n_a = count.item<double>();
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

void RunningNormalizerImpl::update(const torch::Tensor& x, const ShardGroup* shards) {
  if (shards == nullptr || shards->shards() == 1) {
    update(x);
    return;
  }
  torch::NoGradGuard ng;
  const int local = shards->local_shards();
  const int64_t rows = x.size(0) / local, dim = x.size(1);
  std::vector<std::vector<double>> part(static_cast<size_t>(local));
  for (int l = 0; l < local; ++l) {  // per shard: rows, mean [dim], variance [dim]
    const auto x64 = x.slice(0, l * rows, (l + 1) * rows).to(torch::kFloat64);
    const auto m = x64.mean(0).contiguous(), v = x64.var(0, /*unbiased=*/false).contiguous();
    auto& p = part[static_cast<size_t>(l)];
    p.push_back(static_cast<double>(rows));
    p.insert(p.end(), m.data_ptr<double>(), m.data_ptr<double>() + dim);
    p.insert(p.end(), v.data_ptr<double>(), v.data_ptr<double>() + dim);
  }
  const auto opts = torch::TensorOptions().dtype(torch::kFloat64);
  for (auto& p : shards->allgather(part)) {
    if (p[0] <= 0) continue;
    merge(p[0], torch::from_blob(p.data() + 1, {dim}, opts).clone(), torch::from_blob(p.data() + 1 + dim, {dim}, opts).clone());
  }
}

torch::Tensor RunningNormalizerImpl::stddev() const {
  return var.sqrt().clamp_min(eps);
}

torch::Tensor RunningNormalizerImpl::normalize(const torch::Tensor& x) const {
  return (x - mean) / stddev();
}

}  // namespace quadfx::train
