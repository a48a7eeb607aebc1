// The estimator's training data: rollouts of a policy over randomised and switching floors,
// collected on this process's shards of the run's envs, and the run's input statistics.
// Private to quadfx-train; LibTorch.
#pragma once

#include <random>
#include <utility>
#include <vector>

#include "trainer_common.hpp"

namespace quadfx::train {

struct EstimatorData {
  torch::Tensor x;     // [E, T, kEstimatorInputSize] raw (normalised in place once the statistics are known)
  torch::Tensor mu;    // [E, T]
  torch::Tensor mask;  // [E, T] 1 where valid (before any fall)
  torch::Tensor after_switch;  // [E, T] 1 within kSwitchWindowS of a floor switch (not the first floor)
};

/// The settling time the estimator targets ask of the estimate after a switch of floor: the validation
/// error over the samples this long after a switch is printed beside the others.
inline constexpr double kSwitchWindowS = 1.5;

/// Wall time of a collection, s: the policy's forward passes, and the env steps (physics,
/// controller, reward) with the copies of the estimator inputs.
struct CollectTimes {
  double policy_s = 0, env_s = 0;
};

/// One round of `steps` policy steps on env (this process's envs, where `layout` puts them).
/// Floors: effective mu 0.05 .. 1.25, 75 % `multiply`; `low_share` of those `multiply` floors
/// from the slippery end (0.05 .. 0.5, where the decision layer acts), the rest uniform. Each env
/// switches floor at random times, `switch_every_s` apart on average (exponential gaps). Every
/// process draws the floors and switch times of all the run's envs from `rng` (the generators
/// stay in step) and applies its own; the policy runs per local shard.
EstimatorData collect_estimator_data(OnPolicyRunner& runner, LocomotionEnv& env, const ShardLayout& layout, int steps,
                                     std::mt19937_64& rng, float low_share, float switch_every_s, CollectTimes& times);

/// Mean and (unbiased) std over every sample of the run's rounds ([E, T, w] rows, every shard's),
/// as float tensors [w]. One shard: torch's mean(0) and std(0) of the samples; more: the shards'
/// sums in double, added in shard order.
std::pair<torch::Tensor, torch::Tensor> input_moments(const std::vector<EstimatorData>& rounds, const ShardLayout& layout,
                                                      const ShardGroup* group);

}  // namespace quadfx::train
