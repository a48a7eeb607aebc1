// ShardGroup over MPI_COMM_WORLD: one shard per rank. Built only with QUADFX_WITH_MPI.
//
// The ordered gradient sum is a reduce-scatter written as MPI_Alltoall (rank r receives chunk r
// of every rank's vector and adds them in rank order) followed by MPI_Allgather of the summed
// chunks: each rank sends and receives about 2 n (R - 1) / R floats, as a ring MPI_Allreduce
// does, but the addition order is fixed (MPI_Allreduce's is the library's choice).
#define OMPI_SKIP_MPICXX 1  // the C API only (Open MPI's C++ bindings need their own library)
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "quadfx/train/shards.hpp"

namespace quadfx::train {
namespace {

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("MPI: ") + what + " failed");
}

class MpiShards final : public ShardGroup {
 public:
  MpiShards() {
    int inited = 0;
    MPI_Initialized(&inited);
    if (!inited) {
      check(MPI_Init(nullptr, nullptr), "MPI_Init");
      std::atexit([] {
        int finalized = 0;
        MPI_Finalized(&finalized);
        if (!finalized) MPI_Finalize();
      });
    }
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  }
  int shards() const override { return size_; }
  int local_shards() const override { return 1; }
  int first_local_shard() const override { return rank_; }
  bool is_root() const override { return rank_ == 0; }

  std::vector<std::vector<double>> allgather(const std::vector<std::vector<double>>& local) const override {
    if (local.size() != 1) throw std::logic_error("MpiShards::allgather: one partial per rank");
    const int k = static_cast<int>(local[0].size());
    std::vector<double> all(static_cast<size_t>(k) * size_);
    check(MPI_Allgather(local[0].data(), k, MPI_DOUBLE, all.data(), k, MPI_DOUBLE, MPI_COMM_WORLD), "MPI_Allgather");
    std::vector<std::vector<double>> out(static_cast<size_t>(size_));
    for (int s = 0; s < size_; ++s) out[s].assign(all.begin() + static_cast<std::ptrdiff_t>(s) * k,
                                                  all.begin() + static_cast<std::ptrdiff_t>(s + 1) * k);
    return out;
  }

  std::vector<double> allgather_concat(const std::vector<double>& local) const override {
    const int k = static_cast<int>(local.size());
    std::vector<int> counts(static_cast<size_t>(size_)), offsets(static_cast<size_t>(size_));
    check(MPI_Allgather(&k, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD), "MPI_Allgather");
    int total = 0;
    for (int s = 0; s < size_; ++s) {
      offsets[s] = total;
      total += counts[s];
    }
    std::vector<double> out(static_cast<size_t>(total));
    check(MPI_Allgatherv(local.data(), k, MPI_DOUBLE, out.data(), counts.data(), offsets.data(), MPI_DOUBLE,
                         MPI_COMM_WORLD),
          "MPI_Allgatherv");
    return out;
  }

  void sum_in_order(const std::vector<const float*>& local, std::int64_t n, float* out) const override {
    if (local.size() != 1) throw std::logic_error("MpiShards::sum_in_order: one vector per rank");
    if (size_ == 1) {
      std::copy(local[0], local[0] + n, out);
      return;
    }
    const std::int64_t chunk = (n + size_ - 1) / size_;
    send_.assign(static_cast<size_t>(chunk) * size_, 0.0f);
    std::copy(local[0], local[0] + n, send_.begin());
    recv_.resize(send_.size());
    check(MPI_Alltoall(send_.data(), static_cast<int>(chunk), MPI_FLOAT, recv_.data(), static_cast<int>(chunk),
                       MPI_FLOAT, MPI_COMM_WORLD),
          "MPI_Alltoall");
    // recv_ holds chunk `rank_` of every rank's vector, rank 0 first: add them in that order.
    std::vector<const float*> parts(static_cast<size_t>(size_));
    for (int s = 0; s < size_; ++s) parts[s] = recv_.data() + static_cast<std::ptrdiff_t>(s) * chunk;
    mine_.resize(static_cast<size_t>(chunk));
    add_in_order(parts, chunk, mine_.data());
    check(MPI_Allgather(mine_.data(), static_cast<int>(chunk), MPI_FLOAT, send_.data(), static_cast<int>(chunk),
                        MPI_FLOAT, MPI_COMM_WORLD),
          "MPI_Allgather");
    std::copy(send_.begin(), send_.begin() + n, out);
  }

 private:
  int size_ = 1, rank_ = 0;
  mutable std::vector<float> send_, recv_, mine_;
};

}  // namespace

bool mpi_available() { return true; }
std::unique_ptr<ShardGroup> mpi_shards() { return std::make_unique<MpiShards>(); }

}  // namespace quadfx::train
