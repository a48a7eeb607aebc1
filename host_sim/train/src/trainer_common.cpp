// quadfx-train: what the sub-commands share (policy files, export helpers, the options'
// configs). LibTorch translation unit.
#include "trainer_common.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "quadfx/fw/gait.hpp"
#include "quadfx/sim/controllers.hpp"
#include "quadfx/train/mirror.hpp"

namespace quadfx::train {

std::vector<int> parse_hidden(const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    std::size_t used = 0;
    long v = 0;
    try {
      v = std::stol(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size()) throw std::invalid_argument("--hidden: '" + item + "' is not a layer size (integer)");
    if (v <= 0 || v > 4096) throw std::invalid_argument("--hidden: layer size " + item + " out of range 1..4096");
    out.push_back(static_cast<int>(v));
  }
  if (out.empty()) throw std::invalid_argument("--hidden: no layer sizes in '" + text + "'");
  return out;
}

std::string join(const std::vector<int>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + std::to_string(v[i]);
  return s;
}

void set_compute_threads(int n) {
  n = std::max(1, n);
  torch::set_num_threads(n);
  // Looked up at run time: LibTorch links the system BLAS, which may or may not be OpenBLAS.
  using SetThreads = void (*)(int);
  if (void* f = dlsym(RTLD_DEFAULT, "openblas_set_num_threads")) reinterpret_cast<SetThreads>(f)(n);
}

int make_shard_group(const char* command, bool mpi, int shards, int envs, std::unique_ptr<ShardGroup>& group) {
  if (mpi) {
    if (shards != 1) {
      std::fprintf(stderr, "quadfx-train %s: --shards is for one process; with --mpi the ranks are the shards\n", command);
      return 2;
    }
    group = mpi_shards();
  } else if (launcher_world_size() > 1) {
    std::fprintf(stderr, "quadfx-train %s: started as one of %d processes of a launcher (mpirun/srun): add --mpi\n",
                 command, launcher_world_size());
    return 2;
  } else if (shards > 1) {
    group = std::make_unique<LocalShards>(shards);
  }
  const int n = group ? group->shards() : 1;
  if (envs % n != 0) {
    std::fprintf(stderr, "quadfx-train %s: --envs %d do not split into %d equal shards (%s)\n", command, envs, n,
                 mpi ? "MPI ranks" : "--shards");
    return 2;
  }
  return 0;
}

std::string codegen_exe(const std::string& given) {
  if (!given.empty()) return given;
  const std::string dir = sim::executable_dir();
  return ((dir.empty() ? fs::current_path() : fs::path(dir)) / "quadfx-codegen").string();
}

fw::ContactMode parse_contact(const std::string& s) {
  fw::ContactMode m;
  if (!fw::parse_contact_mode(s.c_str(), &m)) throw std::invalid_argument("--contact: '" + s + "' is not tanh or binary");
  return m;
}

cg::Tensor to_cg(const torch::Tensor& t) {
  const auto c = t.detach().to(torch::kFloat64).contiguous();
  cg::Tensor out;
  out.dtype = cg::DType::F32;
  for (auto d : c.sizes()) out.shape.push_back(d);
  out.values.assign(c.data_ptr<double>(), c.data_ptr<double>() + c.numel());
  return out;
}

void write_json_atomic(const fs::path& path, const json& j) {
  cg::write_file_atomic(path.string(), j.dump(2) + "\n");
}

int run_codegen(const std::string& exe, const fs::path& spec, const std::string& out_dir) {
  if (out_dir.empty()) return 0;
  if (!fs::exists(exe)) {
    std::fprintf(stderr, "quadfx-train: codegen tool not found at %s (build quadfx-codegen or give --codegen)\n", exe.c_str());
    return 1;
  }
  fs::create_directories(out_dir);
  const std::string cmd = "'" + exe + "' generate --out-dir '" + out_dir + "' '" + spec.string() + "'";
  std::printf("running: %s\n", cmd.c_str());
  std::fflush(stdout);
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    std::fprintf(stderr, "quadfx-train: quadfx-codegen failed (status %d) on %s\n", rc, spec.string().c_str());
    return 1;
  }
  return 0;
}

void plot_curves(const fs::path& csv, const fs::path& png) {
  // plot_rewards.py of the source tree the executable was built in (found from the executable,
  // no source path compiled in), or of an installed share/quadfx/.
  const std::string script =
      sim::find_near_executable({"host_sim/train/plot_rewards.py", "share/quadfx/plot_rewards.py"});
  if (script.empty() || !fs::exists("/usr/bin/python3")) return;
  const std::string cmd = "/usr/bin/python3 '" + script + "' '" + csv.string() + "' '" + png.string() + "' > /dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "quadfx-train: plotting %s failed\n", png.string().c_str());
}

std::string fmt_eta(double s) {
  char buf[32];
  const int m = static_cast<int>(s / 60.0);
  std::snprintf(buf, sizeof buf, "%dm%02ds", m, static_cast<int>(s - 60.0 * m));
  return buf;
}

/// "NAME=W" -> c.weight[NAME] = W; an unknown name or a non-finite weight is an error that
/// lists the names.
void apply_reward_weight(const std::string& item, RewardConfig& c) {
  const std::size_t eq = item.find('=');
  std::string names;
  for (const RewardTermInfo& t : kRewardTerms) names += std::string(names.empty() ? "" : ", ") + t.name;
  if (eq == std::string::npos) {
    throw std::invalid_argument("--reward-weight '" + item + "': expected NAME=W (names: " + names + ")");
  }
  const std::string name = item.substr(0, eq), value = item.substr(eq + 1);
  double w = 0.0;
  std::size_t used = 0;
  try {
    w = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != value.size() || !std::isfinite(w) || std::fabs(w) > 1e4) {
    throw std::invalid_argument("--reward-weight '" + item + "': '" + value + "' is not a finite number within +-1e4");
  }
  for (int k = 0; k < kNumRewardTerms; ++k) {
    if (name == kRewardTerms[static_cast<std::size_t>(k)].name) {
      c.weight[static_cast<std::size_t>(k)] = w;
      return;
    }
  }
  throw std::invalid_argument("--reward-weight '" + item + "': unknown term '" + name + "' (names: " + names + ")");
}

LocomotionEnvConfig env_config(const PolicyOptions& o) {
  LocomotionEnvConfig c;
  c.num_envs = o.envs;
  c.threads = o.threads;
  c.seed = o.seed;
  c.contact = parse_contact(o.contact);
  c.episode_s = o.episode_s;
  c.start_level = std::max(0, o.start_level);
  c.reward = RewardConfig::quadfx(o.tracking_scale);
  c.reward.sigma_foot_vel = o.stance_vel_sigma;
  c.reward.weight[kRewStanceAirborne] = -static_cast<double>(o.stance_airborne_weight);
  c.reward.weight[kRewFall] = -static_cast<double>(o.fall_penalty);
  c.reward_shaped_velocity = o.velocity_target == "shaped";
  for (const std::string& item : o.reward_weights) apply_reward_weight(item, c.reward);
  c.curriculum = !o.hold_level;
  c.trot_prob_override = o.trot_share;
  c.ranges.com_cue_prob = o.com_cue;
  c.ranges.com_min_m = o.com_min;
  if (o.vx_min <= 10.0f) c.ranges.vx_min = o.vx_min;
  if (o.other_gait_vx_min > -10.0f) c.ranges.other_gait_vx_min = o.other_gait_vx_min;
  if (o.other_gait_vx_max >= 0.0f) c.ranges.other_gait_vx_max = o.other_gait_vx_max;
  if (o.other_gait_freq_min >= 0.0f) c.ranges.other_gait_freq_min = o.other_gait_freq_min;
  if (o.other_gait_mu_min >= 0.0f) c.ranges.other_gait_mu_min = o.other_gait_mu_min;
  if (o.low_mu_share >= 0.0f) c.ranges.low_mu_prob = o.low_mu_share;
  c.ranges.straight_prob = o.straight_share;
  c.heading_gain = o.heading_gain;
  c.odometry_load_floor_n = o.odometry_load_floor_n;
  c.odometry_load_loops = o.odometry_load_loops;
  c.position_gain = o.position_gain;
  c.position_v_max_along_mps = o.position_along_max;
  c.reward.sigma_yaw = o.yaw_sigma;
  c.reward.sigma_vel = o.vel_sigma;
  c.anchor_gaits = 0;
  c.anchor_mu_min = o.anchor_mu_min;
  if (o.anchor_weight > 0.0f) {
    std::stringstream ss(o.anchor_gaits);
    std::string name;
    while (std::getline(ss, name, ',')) {
      fw::Gait g;
      if (!fw::parse_gait(name.c_str(), &g)) {
        throw std::invalid_argument("--anchor-gaits: unknown gait '" + name + "' (pronk, trot, pace, bound)");
      }
      c.anchor_gaits |= 1u << static_cast<unsigned>(g);
    }
  }
  return c;
}

json load_recipe(const std::string& path) {
  const std::string where = path.empty() ? std::string("the compiled-in recipe.json") : path;
  try {
    if (path.empty()) return json::parse(kRecipeText);
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open it");
    return json::parse(in);
  } catch (const json::exception& e) {
    throw std::runtime_error("recipe " + where + ": " + e.what());
  }
}

PpoConfig recipe_ppo(const json& recipe, const std::string& where) {
  if (!recipe.is_object() || !recipe.contains("ppo") || !recipe["ppo"].is_object()) {
    throw std::runtime_error("recipe " + where + ": no \"ppo\" object");
  }
  PpoConfig p;
  const json& j = recipe["ppo"];
  const std::vector<std::pair<const char*, float*>> floats = {
      {"init_std", &p.init_std}, {"clip", &p.clip}, {"value_loss_coef", &p.value_loss_coef},
      {"entropy_coef", &p.entropy_coef}, {"gamma", &p.gamma}, {"lambda", &p.lambda},
      {"learning_rate", &p.learning_rate}, {"max_grad_norm", &p.max_grad_norm}, {"desired_kl", &p.desired_kl},
      {"lr_min", &p.lr_min}, {"lr_max", &p.lr_max}};
  const std::vector<std::pair<const char*, int*>> ints = {
      {"steps_per_env", &p.steps_per_env}, {"epochs", &p.epochs}, {"minibatches", &p.minibatches}};
  size_t known = 0;
  for (const auto& [name, field] : floats) {
    if (!j.contains(name) || !j[name].is_number()) {
      throw std::runtime_error("recipe " + where + ": ppo." + name + " missing or not a number");
    }
    *field = j[name].get<float>();
    ++known;
  }
  for (const auto& [name, field] : ints) {
    if (!j.contains(name) || !j[name].is_number_integer() || j[name].get<int>() < 1) {
      throw std::runtime_error("recipe " + where + ": ppo." + name + " missing or not a positive integer");
    }
    *field = j[name].get<int>();
    ++known;
  }
  if (j.size() != known) {
    for (const auto& item : j.items()) {
      bool found = false;
      for (const auto& f : floats) found = found || item.key() == f.first;
      for (const auto& f : ints) found = found || item.key() == f.first;
      if (!found) throw std::runtime_error("recipe " + where + ": unknown entry ppo." + item.key());
    }
  }
  return p;
}

PpoConfig ppo_config(const std::vector<int>& hidden, const PolicyOptions& o) {
  PpoConfig p = recipe_ppo(load_recipe(o.recipe), o.recipe.empty() ? "recipe.json (compiled in)" : o.recipe);
  p.actor_hidden = hidden;
  p.critic_hidden = hidden;
  if (o.init_std >= 0.0f) p.init_std = o.init_std;
  if (o.steps_per_env >= 0) p.steps_per_env = o.steps_per_env;
  if (o.learning_rate >= 0.0f) p.learning_rate = o.learning_rate;
  p.obs_clip = kObsClip;
  p.anchor_coef = o.anchor_weight;
  p.mirror_coef = o.mirror_weight;
  p.learner_threads = o.learner_threads;
  if (o.entropy_coef >= 0.0f) p.entropy_coef = o.entropy_coef;
  if (o.mirror_weight > 0.0f) {
    const auto& mo = mirror_observation();
    const auto& ma = mirror_action();
    p.mirror_obs_source.assign(mo.source.begin(), mo.source.end());
    p.mirror_obs_sign.assign(mo.sign.begin(), mo.sign.end());
    p.mirror_act_source.assign(ma.source.begin(), ma.source.end());
    p.mirror_act_sign.assign(ma.sign.begin(), ma.sign.end());
  }
  return p;
}

json read_train_config(const fs::path& dir) {
  const fs::path p = dir / "train_config.json";
  if (!fs::exists(p)) return json::object();
  std::ifstream in(p);
  return json::parse(in);
}

// --- exported policies as a source of weights ----------------------------------------------
// A policy can come from a checkpoint (checkpoint.pt, beside its train_config.json) or from an
// export (policy.safetensors, as committed in weights/): the export holds the actor, its input
// normalisation and action std, and its metadata the hidden sizes, contact schedule and the
// iterations/samples it was trained for. The critic is not exported.

bool is_export(const fs::path& p) { return p.extension() == ".safetensors"; }

/// Hidden sizes and contact schedule of a policy file of either kind.
void policy_shape(const fs::path& p, std::string& hidden, std::string& contact) {
  if (is_export(p)) {
    const cg::TensorFile f = cg::read_safetensors(p.string());
    const auto h = f.metadata.find("hidden"), c = f.metadata.find("contact");
    if (h == f.metadata.end() || !f.has("actor.0.weight") || !f.has("obs_normalizer.mean")) {
      throw std::runtime_error(p.string() + ": not an exported quadfx policy (needs metadata 'hidden', tensors "
                               "actor.*, obs_normalizer.*, action_std)");
    }
    hidden = h->second;
    if (c != f.metadata.end()) contact = c->second;
    return;
  }
  const json cfg = read_train_config(p.parent_path());
  hidden = cfg.value("hidden", hidden);
  contact = cfg.value("contact", contact);
}

torch::Tensor to_torch(const cg::Tensor& t, const std::vector<std::int64_t>& shape, const std::string& where) {
  if (t.shape != shape) {
    std::string want, got;
    for (auto d : shape) want += (want.empty() ? "" : "x") + std::to_string(d);
    for (auto d : t.shape) got += (got.empty() ? "" : "x") + std::to_string(d);
    throw std::runtime_error(where + ": shape " + got + ", this network needs " + want);
  }
  std::vector<float> v(t.values.begin(), t.values.end());
  return torch::from_blob(v.data(), {static_cast<std::int64_t>(v.size())}).clone().reshape(shape);
}

/// The actor, input normalisation and action std of an exported policy, as a frozen network.
AnchorPolicy exported_actor(const cg::TensorFile& f, const std::vector<int>& hidden, int obs_dim, int act_dim) {
  const std::string& p = f.path;
  AnchorPolicy a;
  a.actor = make_mlp(obs_dim, hidden, act_dim);
  torch::NoGradGuard ng;
  for (auto& item : a.actor->named_parameters()) {
    const std::string name = "actor." + item.key();
    item.value().copy_(to_torch(f.get(name), item.value().sizes().vec(), p + ": " + name));
  }
  a.obs_mean = to_torch(f.get("obs_normalizer.mean"), {obs_dim}, p + ": obs_normalizer.mean");
  a.obs_std = to_torch(f.get("obs_normalizer.std"), {obs_dim}, p + ": obs_normalizer.std");
  a.action_std = to_torch(f.get("action_std"), {act_dim}, p + ": action_std");
  if (!(a.obs_std.min().item<float>() > 0.0f) || !(a.action_std.min().item<float>() > 0.0f)) {
    throw std::runtime_error(p + ": obs_normalizer.std and action_std must be positive");
  }
  a.obs_clip = kObsClip;
  return a;
}

/// Loads a policy of either kind into `runner`. From an export: the actor, the observation
/// normaliser (with the sample count it was trained on, so it moves slowly) and the action std;
/// the critic and optimiser stay fresh, and the runner counts on from the export's iterations.
void load_policy(OnPolicyRunner& runner, const fs::path& p) {
  if (!is_export(p)) {
    runner.load(p.string());
    return;
  }
  auto& model = runner.ppo().model();
  const int obs_dim = static_cast<int>(runner.ppo().obs_normalizer()->mean.size(0));
  const int act_dim = static_cast<int>(model->log_std.size(0));
  std::vector<int> hidden;
  for (size_t i = 0; i + 1 < model->actor->size(); i += 2) {
    hidden.push_back(static_cast<int>(model->actor->ptr<torch::nn::LinearImpl>(i)->weight.size(0)));
  }
  const cg::TensorFile f = cg::read_safetensors(p.string());
  const AnchorPolicy a = exported_actor(f, hidden, obs_dim, act_dim);
  torch::NoGradGuard ng;
  auto dst = model->actor->parameters(), src = a.actor->parameters();
  for (size_t i = 0; i < dst.size(); ++i) dst[i].copy_(src[i]);
  model->log_std.copy_(a.action_std.log());
  auto& norm = runner.ppo().obs_normalizer();
  norm->mean.copy_(a.obs_mean);
  norm->var.copy_(a.obs_std.pow(2));
  auto meta = [&](const char* k) {
    const auto it = f.metadata.find(k);
    return it == f.metadata.end() ? 0LL : std::atoll(it->second.c_str());
  };
  norm->count.fill_(static_cast<double>(std::max(1LL, meta("samples"))));
  runner.set_progress(static_cast<int>(meta("iterations")), meta("samples"));
}

}  // namespace quadfx::train
