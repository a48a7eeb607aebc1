#include "quadfx/train/sharded_gradient.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace quadfx::train {

ShardedGradient::ShardedGradient(std::vector<torch::Tensor> params, int local_shards)
    : params_(std::move(params)), local_(local_shards) {
  if (local_shards < 1) throw std::invalid_argument("ShardedGradient: local_shards " + std::to_string(local_shards));
  for (const auto& p : params_) n_ += p.numel();
  rows_.assign(static_cast<size_t>(local_ * n_), 0.0f);
  sum_.assign(static_cast<size_t>(n_), 0.0f);
}

void ShardedGradient::keep(int l) { keep(l, params_); }

void ShardedGradient::keep(int l, const std::vector<torch::Tensor>& params) {
  if (l < 0 || l >= local_) throw std::out_of_range("ShardedGradient::keep: shard " + std::to_string(l));
  if (params.size() != params_.size()) throw std::invalid_argument("ShardedGradient::keep: another network");
  float* row = rows_.data() + static_cast<std::int64_t>(l) * n_;
  for (const auto& p : params) {
    if (p.grad().defined()) {
      const auto g = p.grad().contiguous();
      std::copy(g.data_ptr<float>(), g.data_ptr<float>() + g.numel(), row);
    } else {
      std::fill(row, row + p.numel(), 0.0f);
    }
    row += p.numel();
  }
}

void ShardedGradient::reduce(const ShardGroup& group, const std::vector<bool>& trained) {
  std::vector<const float*> rows;
  for (int l = 0; l < local_; ++l) rows.push_back(rows_.data() + static_cast<std::int64_t>(l) * n_);
  group.sum_in_order(rows, n_, sum_.data());
  const float* g = sum_.data();
  for (size_t k = 0; k < params_.size(); ++k) {
    auto p = params_[k];
    if (trained.empty() || trained[k]) {
      p.mutable_grad() = torch::from_blob(const_cast<float*>(g), p.sizes()).clone();
    } else {
      p.mutable_grad() = torch::Tensor();
    }
    g += p.numel();
  }
}

torch::Tensor per_shard_rows(const ShardLayout& layout, const torch::Tensor& x,
                             const std::function<torch::Tensor(const torch::Tensor&)>& f) {
  if (layout.local_shards == 1) return f(x);
  std::vector<torch::Tensor> parts;
  for (int l = 0; l < layout.local_shards; ++l) {
    parts.push_back(f(x.slice(0, static_cast<std::int64_t>(l) * layout.shard_size,
                              static_cast<std::int64_t>(l + 1) * layout.shard_size)));
  }
  return torch::cat(parts, 0);
}

}  // namespace quadfx::train
