// The gradient of a network summed over the shards of a run in shard order (shards.hpp): the
// one reduction the PPO update and the estimator's training share. Each local shard runs its
// backward pass and keep()s it; reduce() then sets every parameter's gradient to the run's sum,
// the same in every process, so every process takes the same optimiser step.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <vector>

#include "quadfx/train/shards.hpp"

namespace quadfx::train {

class ShardedGradient {
 public:
  /// `params`: the network's parameters, in a fixed order; `local_shards`: this process's shards.
  ShardedGradient(std::vector<torch::Tensor> params, int local_shards);
  /// Copies the parameters' current gradients (zeros where a parameter has none) into the row
  /// of local shard `l` (0 <= l < local_shards).
  void keep(int l);
  /// The same from another copy of the network (`params` in the same order and shapes): the
  /// gradient a learner thread computed on its own copy.
  void keep(int l, const std::vector<torch::Tensor>& params);
  /// Every parameter's gradient := the sum of the run's shards' rows, in shard order. A
  /// parameter with trained[k] false is left without a gradient (so the optimiser leaves it
  /// alone); an empty `trained`: every parameter is trained.
  void reduce(const ShardGroup& group, const std::vector<bool>& trained = {});

 private:
  std::vector<torch::Tensor> params_;
  std::int64_t n_ = 0;
  int local_ = 1;
  std::vector<float> rows_, sum_;  // [local shards x n_], [n_]
};

/// f applied to each local shard's rows of x on their own ([local_shards x shard_size] rows in
/// shard order), the results concatenated: as each shard's MPI rank computes it (a GEMM's result
/// for a row can depend on how many rows it is given). One local shard: f(x).
torch::Tensor per_shard_rows(const ShardLayout& layout, const torch::Tensor& x,
                             const std::function<torch::Tensor(const torch::Tensor&)>& f);

}  // namespace quadfx::train
