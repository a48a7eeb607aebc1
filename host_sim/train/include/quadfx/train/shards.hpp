// The environments of a PPO run split into W equal shards of consecutive env indices, and the
// sums over them. A shard is what one MPI rank collects on; W shards can also live in one
// process (LocalShards), which reduces exactly as W ranks would. Every sum over the
// environments (normaliser statistics, advantage moments, losses, gradients, reward terms,
// curriculum windows) is formed per shard and the W partials are added in shard order, so a
// run's arithmetic depends on W only, not on how the shards are spread over processes: 2 ranks
// of 128 envs train bit for bit what one process with 256 envs and W = 2 trains. With W = 1
// every sum is the single-process one (the run of a build without MPI).
// No LibTorch here (the environment library uses it).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

namespace quadfx::train {

class ShardGroup {
 public:
  virtual ~ShardGroup() = default;
  /// W, the shards of the whole run.
  virtual int shards() const = 0;
  /// The shards this process holds: [first_local_shard(), first_local_shard() + local_shards()).
  virtual int local_shards() const = 0;
  virtual int first_local_shard() const = 0;
  /// The process that writes checkpoints, logs and exports.
  virtual bool is_root() const = 0;
  /// Every shard's partial, in shard order: `local` holds local_shards() vectors of one common
  /// length K (the same K in every process); returns W vectors of length K, the same in every
  /// process.
  virtual std::vector<std::vector<double>> allgather(const std::vector<std::vector<double>>& local) const = 0;
  /// Concatenation, in process order, of each process's `local` (lengths may differ).
  virtual std::vector<double> allgather_concat(const std::vector<double>& local) const = 0;
  /// out[j] = sum over the W shards, in shard order, of shard s's grads[s][j] (j < n); `local`
  /// holds local_shards() pointers to this process's shards' n values. Every process gets the
  /// same out.
  virtual void sum_in_order(const std::vector<const float*>& local, std::int64_t n, float* out) const = 0;

  /// Elementwise sum of the W shards' partials in shard order (shard 0's values, then + shard 1's, ...).
  std::vector<double> sum(const std::vector<std::vector<double>>& local) const;
};

/// All W shards in this process (no communication).
class LocalShards final : public ShardGroup {
 public:
  explicit LocalShards(int shards);
  int shards() const override { return shards_; }
  int local_shards() const override { return shards_; }
  int first_local_shard() const override { return 0; }
  bool is_root() const override { return true; }
  std::vector<std::vector<double>> allgather(const std::vector<std::vector<double>>& local) const override;
  std::vector<double> allgather_concat(const std::vector<double>& local) const override { return local; }
  void sum_in_order(const std::vector<const float*>& local, std::int64_t n, float* out) const override;

 private:
  int shards_;
};

/// Ordered sum of W float vectors: out = ((v_0 + v_1) + v_2) + ...  (the one addition order).
void add_in_order(const std::vector<const float*>& shards, std::int64_t n, float* out);

/// True when this binary was built with MPI (QUADFX_WITH_MPI).
bool mpi_available();
/// The ranks of the MPI job this process belongs to, one shard each (MPI_Init on first use,
/// MPI_Finalize at exit). Throws std::runtime_error when the binary has no MPI.
std::unique_ptr<ShardGroup> mpi_shards();
/// Processes of the job that started this one, from the launcher's environment (Open MPI's
/// OMPI_COMM_WORLD_SIZE, PMI_SIZE, srun's SLURM_STEP_NUM_TASKS); 1 when none.
int launcher_world_size();

/// Where a process's envs sit in the run: its n_local envs are local_shards shards of
/// shard_size envs each, the first at global env index env_begin, of n_global in all.
struct ShardLayout {
  int shards = 1, local_shards = 1, shard_size = 0, n_local = 0, n_global = 0, env_begin = 0;
};
/// Layout of n_local envs on `group` (nullptr: one shard); throws std::invalid_argument when
/// n_local is not a multiple of the local shards.
ShardLayout shard_layout(int n_local, const ShardGroup* group);

}  // namespace quadfx::train
