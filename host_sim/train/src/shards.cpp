#include "quadfx/train/shards.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace quadfx::train {

std::vector<double> ShardGroup::sum(const std::vector<std::vector<double>>& local) const {
  const std::vector<std::vector<double>> all = allgather(local);
  std::vector<double> total = all.front();
  for (size_t s = 1; s < all.size(); ++s) {
    for (size_t k = 0; k < total.size(); ++k) total[k] += all[s][k];
  }
  return total;
}

LocalShards::LocalShards(int shards) : shards_(shards) {
  if (shards < 1) throw std::invalid_argument("LocalShards: shards must be >= 1, got " + std::to_string(shards));
}

std::vector<std::vector<double>> LocalShards::allgather(const std::vector<std::vector<double>>& local) const {
  if (static_cast<int>(local.size()) != shards_) {
    throw std::logic_error("LocalShards::allgather: " + std::to_string(local.size()) + " partials for " +
                           std::to_string(shards_) + " shards");
  }
  return local;
}

void LocalShards::sum_in_order(const std::vector<const float*>& local, std::int64_t n, float* out) const {
  add_in_order(local, n, out);
}

void add_in_order(const std::vector<const float*>& shards, std::int64_t n, float* out) {
  for (std::int64_t j = 0; j < n; ++j) out[j] = shards.front()[j];
  for (size_t s = 1; s < shards.size(); ++s) {
    const float* v = shards[s];
    for (std::int64_t j = 0; j < n; ++j) out[j] += v[j];
  }
}

int launcher_world_size() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "SLURM_STEP_NUM_TASKS"}) {
    if (const char* v = std::getenv(name)) {
      const int n = std::atoi(v);
      if (n > 0) return n;
    }
  }
  return 1;
}

ShardLayout shard_layout(int n_local, const ShardGroup* group) {
  ShardLayout l;
  l.n_local = n_local;
  if (group != nullptr) {
    l.shards = group->shards();
    l.local_shards = group->local_shards();
  }
  if (n_local <= 0 || n_local % l.local_shards != 0) {
    throw std::invalid_argument("shards: " + std::to_string(n_local) + " envs do not split into " +
                                std::to_string(l.local_shards) + " equal shards");
  }
  l.shard_size = n_local / l.local_shards;
  l.n_global = l.shard_size * l.shards;
  l.env_begin = group != nullptr ? group->first_local_shard() * l.shard_size : 0;
  return l;
}

#ifndef QUADFX_WITH_MPI
bool mpi_available() { return false; }
std::unique_ptr<ShardGroup> mpi_shards() {
  throw std::runtime_error("this quadfx-train was built without MPI (install libopenmpi-dev and reconfigure)");
}
#endif

}  // namespace quadfx::train
