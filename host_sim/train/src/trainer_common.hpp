// quadfx-train: what the sub-commands (policy.cpp, estimator.cpp, eval.cpp) share. Private to
// the tool; LibTorch.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadfx/codegen/safetensors.hpp"
#include "quadfx/fw/contact.hpp"
#include "quadfx/train/app.hpp"
#include "quadfx/train/locomotion_env.hpp"
#include "quadfx/train/ppo.hpp"

namespace quadfx::train {

namespace fs = std::filesystem;
namespace cg = quadfx::codegen;
using json = nlohmann::json;

inline constexpr float kObsClip = 5.0f;  // normalised observations clipped to +-5 (training = firmware)

// ---- options
/// "256,128,64" -> {256, 128, 64}; throws std::invalid_argument naming --hidden.
std::vector<int> parse_hidden(const std::string& text);
std::string join(const std::vector<int>& v);
fw::ContactMode parse_contact(const std::string& s);
/// "NAME=W" -> c.weight[NAME] = W; an unknown name or a non-finite weight is an error that
/// lists the names.
void apply_reward_weight(const std::string& item, RewardConfig& c);
LocomotionEnvConfig env_config(const PolicyOptions& o);
/// The recipe's PPO hyper-parameters (its "ppo" object), with the options o gives in their place.
PpoConfig ppo_config(const std::vector<int>& hidden, const PolicyOptions& o);

/// The shards of a run (shards.hpp) into `group`: the MPI job's ranks (`mpi`), `shards` in
/// this process (> 1), or none (one process, one shard: group stays empty). Returns 0, or 2
/// after one line on stderr naming `command` when the request is refused: --shards with --mpi,
/// a process of a launcher (mpirun/srun) without --mpi, `envs` that do not split into equal shards.
int make_shard_group(const char* command, bool mpi, int shards, int envs, std::unique_ptr<ShardGroup>& group);

// ---- the recipe (host_sim/train/recipe.json)
/// The recipe compiled into this binary, byte for byte.
extern const char* const kRecipeText;
/// The recipe at `path`, or the compiled-in one when path is empty; throws std::runtime_error
/// naming the file and the entry on a malformed one.
json load_recipe(const std::string& path);
/// Its "ppo" object as a PpoConfig: every scalar hyper-parameter must be there, and nothing else.
PpoConfig recipe_ppo(const json& recipe, const std::string& where);

/// LibTorch's intra-op threads and, when LibTorch's BLAS is OpenBLAS, OpenBLAS's own threads:
/// both to n. OpenBLAS starts one thread per core and spins them between calls; beside the
/// simulation threads (and any other load) that made its GEMMs several times slower than on one
/// thread (1536 x 256 x 128: 14 against 42 GFLOP/s, host_sim/train/README.md).
void set_compute_threads(int n);

// ---- files and tools
/// --codegen, else quadfx-codegen beside this executable.
std::string codegen_exe(const std::string& given);
cg::Tensor to_cg(const torch::Tensor& t);
void write_json_atomic(const fs::path& path, const json& j);
/// Runs quadfx-codegen on a spec into out_dir (nothing when out_dir is empty); 0 or 1.
int run_codegen(const std::string& exe, const fs::path& spec, const std::string& out_dir);
/// reward_curves.png from progress.csv (plot_rewards.py; skipped when it or python3 is missing).
void plot_curves(const fs::path& csv, const fs::path& png);
std::string fmt_eta(double s);
/// <dir>/train_config.json, an empty object when there is none.
json read_train_config(const fs::path& dir);

// ---- exported policies as a source of weights
// A policy can come from a checkpoint (checkpoint.pt, beside its train_config.json) or from an
// export (policy.safetensors, as committed in weights/): the export holds the actor, its input
// normalisation and action std, and its metadata the hidden sizes, contact schedule and the
// iterations/samples it was trained for. The critic is not exported.
bool is_export(const fs::path& p);
/// Hidden sizes and contact schedule of a policy file of either kind.
void policy_shape(const fs::path& p, std::string& hidden, std::string& contact);
torch::Tensor to_torch(const cg::Tensor& t, const std::vector<std::int64_t>& shape, const std::string& where);
/// The actor, input normalisation and action std of an exported policy, as a frozen network.
AnchorPolicy exported_actor(const cg::TensorFile& f, const std::vector<int>& hidden, int obs_dim, int act_dim);
/// Loads a policy of either kind into `runner` (from an export: actor, normaliser, action std;
/// fresh critic and optimiser, the iteration count carried on).
void load_policy(OnPolicyRunner& runner, const fs::path& p);

}  // namespace quadfx::train
