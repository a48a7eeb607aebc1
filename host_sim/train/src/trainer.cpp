// quadfx-train: policy (PPO), export, estimator (LSTM). The only LibTorch translation unit of
// the tool besides ppo.cpp.
#include <torch/torch.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <stdexcept>

#include "quadfx/codegen/safetensors.hpp"
#include "quadfx/fw/gait.hpp"
#include "quadfx/fw/observation.hpp"
#include "quadfx/train/app.hpp"
#include "quadfx/train/locomotion_env.hpp"
#include "quadfx/train/ppo.hpp"

#ifndef QUADFX_TRAIN_PLOT_SCRIPT
#define QUADFX_TRAIN_PLOT_SCRIPT ""
#endif

namespace fs = std::filesystem;
namespace cg = quadfx::codegen;
using json = nlohmann::json;

namespace quadfx::train {
namespace {

constexpr float kObsClip = 5.0f;  // normalised observations clipped to +-5 (training = firmware)

std::vector<int> parse_hidden(const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    const int v = std::stoi(item);
    if (v <= 0 || v > 4096) throw std::invalid_argument("--hidden: layer size " + item + " out of range 1..4096");
    out.push_back(v);
  }
  if (out.empty()) throw std::invalid_argument("--hidden: no layer sizes in '" + text + "'");
  return out;
}

std::string join(const std::vector<int>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + std::to_string(v[i]);
  return s;
}

fs::path exe_dir() {
  std::error_code ec;
  const auto p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::current_path() : p.parent_path();
}

std::string codegen_exe(const std::string& given) {
  if (!given.empty()) return given;
  return (exe_dir() / "quadfx-codegen").string();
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
  const std::string script = QUADFX_TRAIN_PLOT_SCRIPT;
  if (script.empty() || !fs::exists(script) || !fs::exists("/usr/bin/python3")) return;
  const std::string cmd = "/usr/bin/python3 '" + script + "' '" + csv.string() + "' '" + png.string() + "' > /dev/null 2>&1";
  if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "quadfx-train: plotting %s failed\n", png.string().c_str());
}

std::string fmt_eta(double s) {
  char buf[32];
  const int m = static_cast<int>(s / 60.0);
  std::snprintf(buf, sizeof buf, "%dm%02ds", m, static_cast<int>(s - 60.0 * m));
  return buf;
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
  c.curriculum = !o.hold_level;
  c.trot_prob_override = o.trot_share;
  c.ranges.com_cue_prob = o.com_cue;
  if (o.other_gait_vx_min > -10.0f) c.ranges.other_gait_vx_min = o.other_gait_vx_min;
  if (o.other_gait_vx_max >= 0.0f) c.ranges.other_gait_vx_max = o.other_gait_vx_max;
  if (o.other_gait_freq_min >= 0.0f) c.ranges.other_gait_freq_min = o.other_gait_freq_min;
  if (o.other_gait_mu_min >= 0.0f) c.ranges.other_gait_mu_min = o.other_gait_mu_min;
  if (o.low_mu_share >= 0.0f) c.ranges.low_mu_prob = o.low_mu_share;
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

PpoConfig ppo_config(const std::vector<int>& hidden, const PolicyOptions& o) {
  PpoConfig p;
  p.actor_hidden = hidden;
  p.critic_hidden = hidden;
  p.init_std = o.init_std;
  p.steps_per_env = o.steps_per_env;
  p.learning_rate = o.learning_rate;
  p.obs_clip = kObsClip;
  p.anchor_coef = o.anchor_weight;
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

/// Raw observations from deterministic rollouts of the policy (calibration set).
torch::Tensor collect_calibration(OnPolicyRunner& runner, LocomotionEnv& env, int samples) {
  const int n = env.num_envs();
  std::vector<float> obs(static_cast<size_t>(n) * env.obs_dim()), cobs(static_cast<size_t>(n) * env.critic_obs_dim()),
      rew(n), act(static_cast<size_t>(n) * env.act_dim());
  std::vector<std::uint8_t> d(n), to(n);
  env.reset_all(obs.data(), cobs.data());
  std::vector<torch::Tensor> rows;
  int have = 0, t = 0;
  while (have < samples) {
    const auto o = torch::from_blob(obs.data(), {n, env.obs_dim()}).clone();
    if (t >= 25 && t % 5 == 0) {  // skip the first half second, decorrelate
      rows.push_back(o);
      have += n;
    }
    const auto a = runner.act_inference(o).contiguous();
    std::copy(a.data_ptr<float>(), a.data_ptr<float>() + act.size(), act.begin());
    env.step(act.data(), obs.data(), cobs.data(), rew.data(), d.data(), to.data());
    ++t;
  }
  return torch::cat(rows, 0).slice(0, 0, samples);
}

int export_policy(OnPolicyRunner& runner, const PolicyOptions& o, const std::vector<int>& hidden) {
  const fs::path dir = o.export_dir.empty() ? fs::path(o.out) / "export" : fs::path(o.export_dir);
  fs::create_directories(dir);
  auto& model = runner.ppo().model();
  std::map<std::string, cg::Tensor> tensors;
  for (const auto& item : model->named_parameters()) {
    if (item.key().rfind("actor.", 0) == 0) tensors[item.key()] = to_cg(item.value());
  }
  auto& norm = runner.ppo().obs_normalizer();
  tensors["obs_normalizer.mean"] = to_cg(norm->mean);
  tensors["obs_normalizer.std"] = to_cg(norm->stddev());
  tensors["action_std"] = to_cg(model->action_std());
  const std::map<std::string, std::string> meta{
      {"generator", "quadfx-train policy"},
      {"iterations", std::to_string(runner.iteration())},
      {"samples", std::to_string(runner.total_steps())},
      {"contact", o.contact},
      {"seed", std::to_string(o.seed)},
      {"hidden", join(hidden)}};
  const std::string wname = o.name + ".safetensors", cname = o.name + ".calib.safetensors";
  cg::write_safetensors((dir / wname).string(), tensors, meta);

  // Calibration: raw observations of the trained policy walking (fresh envs, own seed).
  LocomotionEnvConfig ec = env_config(o);
  ec.num_envs = 64;
  ec.seed = o.seed + 7777;
  ec.curriculum = false;
  ec.start_level = static_cast<int>(command_curriculum().size()) - 1;
  LocomotionEnv cal_env(ec);
  const auto calib = collect_calibration(runner, cal_env, o.calibration_samples);
  cg::write_safetensors((dir / cname).string(), {{"inputs", to_cg(calib)}}, meta);

  json layers = json::array();
  for (size_t l = 0; l <= hidden.size(); ++l) {
    layers.push_back({{"index", 2 * l}, {"activation", l < hidden.size() ? "elu" : "none"}});
  }
  json spec;
  spec["name"] = o.name;
  spec["comment"] = "locomotion policy (PPO, residual over the reference gait, contact " + o.contact +
                    "), " + std::to_string(runner.iteration()) + " iterations, " +
                    std::to_string(runner.total_steps()) + " samples; output = action before "
                    "PolicyCore::apply (clip 3, scale 0.25 rad there)";
  spec["weights"] = wname;
  spec["calibration"] = cname;
  spec["input_size"] = fw::kPolicyObsSize;
  spec["weight_bits"] = 16;
  spec["headroom"] = 1.25;
  spec["input"] = {{"mean", "obs_normalizer.mean"}, {"std", "obs_normalizer.std"}, {"clip", kObsClip}};
  spec["mlp"] = {{"prefix", "actor"}, {"layers", layers}};
  const fs::path spec_path = dir / (o.name + ".spec.json");
  write_json_atomic(spec_path, spec);
  std::printf("exported %s, %s, %s\n", (dir / wname).string().c_str(), (dir / cname).string().c_str(),
              spec_path.string().c_str());
  return run_codegen(codegen_exe(o.codegen_exe), spec_path, o.codegen_out);
}

}  // namespace

// -------------------------------------------------------------------------------------------
int run_policy(const PolicyOptions& o) {
  try {
    torch::set_num_threads(std::max(1, o.torch_threads));
    const std::vector<int> hidden = parse_hidden(o.hidden);
    const fs::path out(o.out);
    fs::create_directories(out);
    const fs::path ckpt = out / "checkpoint.pt", csv = out / "progress.csv", png = out / "reward_curves.png";
    if (!o.resume && fs::exists(ckpt)) {
      std::fprintf(stderr, "quadfx-train: %s exists: pass --resume to continue it or choose another --out\n",
                   ckpt.string().c_str());
      return 2;
    }
    json cfg = {{"hidden", join(hidden)}, {"contact", o.contact}, {"seed", o.seed}, {"envs", o.envs},
                {"steps_per_env", o.steps_per_env}, {"init_std", o.init_std}, {"episode_s", o.episode_s},
                {"tracking_scale", o.tracking_scale}, {"stance_vel_sigma", o.stance_vel_sigma},
                {"stance_airborne_weight", o.stance_airborne_weight}, {"fall_penalty", o.fall_penalty}};
    if (o.resume && fs::exists(ckpt)) {
      const json old = read_train_config(out);
      if (!old.empty() && (old.value("hidden", "") != cfg["hidden"] || old.value("contact", "") != o.contact)) {
        std::fprintf(stderr, "quadfx-train: --resume: %s was trained with hidden %s contact %s\n",
                     out.string().c_str(), old.value("hidden", "?").c_str(), old.value("contact", "?").c_str());
        return 2;
      }
      if (old.contains("actor_frozen_until")) cfg["actor_frozen_until"] = old["actor_frozen_until"];
    }

    for (const std::string* f : {&o.init_from, &o.anchor}) {
      if (f->empty()) continue;
      if (!is_export(*f) || !fs::exists(*f)) {
        std::fprintf(stderr, "quadfx-train policy: %s: no exported policy (.safetensors) there\n", f->c_str());
        return 2;
      }
      std::string h = o.hidden, c = o.contact;
      policy_shape(*f, h, c);
      if (h != join(hidden) || c != o.contact) {
        std::fprintf(stderr, "quadfx-train policy: %s has hidden %s contact %s; this run: hidden %s contact %s\n",
                     f->c_str(), h.c_str(), c.c_str(), join(hidden).c_str(), o.contact.c_str());
        return 2;
      }
    }
    const LocomotionEnvConfig ec = env_config(o);
    if (ec.ranges.other_gait_vx_min > ec.ranges.other_gait_vx_max) {
      std::fprintf(stderr, "quadfx-train policy: --other-gaits-vx-min %g is above --other-gaits-vx-max %g\n",
                   static_cast<double>(ec.ranges.other_gait_vx_min), static_cast<double>(ec.ranges.other_gait_vx_max));
      return 2;
    }
    if (o.anchor_weight > 0.0f && o.anchor.empty()) {
      std::fprintf(stderr, "quadfx-train policy: --anchor-weight needs --anchor FILE.safetensors\n");
      return 2;
    }

    LocomotionEnv env(ec);
    OnPolicyRunner runner(env, ppo_config(hidden, o), o.seed);
    if (o.resume && fs::exists(ckpt)) {
      runner.load(ckpt.string());
      if (o.start_level >= 0) env.set_level(o.start_level);  // explicit --level wins over the checkpoint
      std::printf("resumed %s at iteration %d (%lld samples), level %d\n", ckpt.string().c_str(),
                  runner.iteration(), static_cast<long long>(runner.total_steps()), env.level());
    } else if (!o.init_from.empty()) {
      load_policy(runner, o.init_from);
      // The run counts on from the export's iterations: a smaller --iterations would stop at once.
      if (o.iterations <= runner.iteration()) {
        std::fprintf(stderr,
                     "quadfx-train policy: --iterations %d: %s was already trained for %d iterations and the "
                     "run counts on from there; ask for --iterations %d to train %d more\n",
                     o.iterations, o.init_from.c_str(), runner.iteration(), runner.iteration() + o.iterations,
                     o.iterations);
        return 2;
      }
      std::printf("initialised the actor from %s (%d iterations, %lld samples); fresh critic, level %d\n",
                  o.init_from.c_str(), runner.iteration(), static_cast<long long>(runner.total_steps()),
                  env.level());
    }
    // The critic-only iterations follow the start of the run they were asked for (kept in
    // train_config.json), so a resumed run does not repeat them.
    if (o.critic_warmup > 0) {
      if (!cfg.contains("actor_frozen_until")) cfg["actor_frozen_until"] = runner.iteration() + o.critic_warmup;
      runner.freeze_actor_until(cfg["actor_frozen_until"].get<int>());
    }
    write_json_atomic(out / "train_config.json", cfg);
    if (o.anchor_weight > 0.0f) {
      runner.set_anchor(exported_actor(cg::read_safetensors(o.anchor), hidden, env.obs_dim(), env.act_dim()));
      std::printf("anchor: %s on %s samples on floors of mu >= %g, weight %g\n", o.anchor.c_str(),
                  o.anchor_gaits.c_str(), static_cast<double>(o.anchor_mu_min), static_cast<double>(o.anchor_weight));
    }
    std::printf("quadfx-train policy: %d envs x %d steps, actor %s, contact %s, %d sim threads, %d torch threads\n",
                o.envs, o.steps_per_env, join(hidden).c_str(), o.contact.c_str(), o.threads, o.torch_threads);

    // progress.csv: one row per iteration. On --resume rows are appended under the existing
    // header (columns matched by name), so the file stays one table across resumes.
    std::vector<std::string> columns;
    const bool append = o.resume && fs::exists(csv);
    if (append) {
      std::ifstream in(csv);
      std::string line;
      std::getline(in, line);
      std::stringstream ss(line);
      std::string c;
      while (std::getline(ss, c, ',')) columns.push_back(c);
    }
    std::ofstream log(csv, append ? std::ios::app : std::ios::trunc);
    runner.learn(
        o.iterations,
        [&](const IterationInfo& it) {
          const double astd = runner.ppo().model()->action_std().mean().item<double>();
          std::map<std::string, double> m = {
              {"iteration", it.iteration}, {"samples", static_cast<double>(it.total_steps)},
              {"steps_per_s", it.steps_per_s}, {"collect_s", it.collect_s}, {"learn_s", it.learn_s},
              {"mean_return", it.mean_return}, {"mean_episode_len", it.mean_episode_len},
              {"mean_step_reward", it.mean_step_reward}, {"kl", it.update.kl},
              {"learning_rate", it.update.learning_rate}, {"value_loss", it.update.value_loss},
              {"surrogate_loss", it.update.surrogate_loss}, {"entropy", it.update.entropy},
              {"action_std", astd}, {"anchor_loss", it.update.anchor_loss}};
          if (columns.empty()) {
            columns = {"iteration", "samples", "steps_per_s", "collect_s", "learn_s", "mean_return",
                       "mean_episode_len", "mean_step_reward", "kl", "learning_rate", "value_loss",
                       "surrogate_loss", "entropy", "action_std", "anchor_loss"};
            for (const auto& kv : it.env_log) columns.push_back(kv.first);
            for (size_t c = 0; c < columns.size(); ++c) log << (c ? "," : "") << columns[c];
            log << "\n";
          }
          for (const auto& kv : it.env_log) m[kv.first] = kv.second;
          for (size_t c = 0; c < columns.size(); ++c) {
            log << (c ? "," : "");
            const auto f = m.find(columns[c]);
            if (f != m.end()) log << f->second;
          }
          log << "\n";
          log.flush();
          std::printf(
              "it %5d/%d | %6.0f steps/s (collect %.2fs learn %.2fs) | return %8.3f len %5.0f | r/step %.5f "
              "[track %.5f gait %.5f stab %.5f constr %.5f] | vel %.2f falls %.2f lvl %.0f | kl %.4f lr %.1e std %.2f | "
              "ETA %s\n",
              it.iteration + 1, it.total_iterations, it.steps_per_s, it.collect_s, it.learn_s, it.mean_return,
              it.mean_episode_len, m["rew_total"], m["grp_kinematic_tracking"], m["grp_gait_execution"],
              m["grp_motion_stability"], m["grp_motion_constraints"], m["tracking_kernel"], m["fall_rate"],
              m["level"], it.update.kl, it.update.learning_rate, astd, fmt_eta(it.eta_s).c_str());
          std::fflush(stdout);
          if ((it.iteration + 1) % 25 == 0) plot_curves(csv, png);
        },
        ckpt.string(), o.checkpoint_every);
    log.close();
    plot_curves(csv, png);
    std::printf("checkpoint %s, log %s, curves %s\n", ckpt.string().c_str(), csv.string().c_str(), png.string().c_str());
    if (!o.do_export) return 0;
    return export_policy(runner, o, hidden);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "quadfx-train policy: %s\n", e.what());
    return 1;
  }
}

int export_policy_only(const PolicyOptions& o) {
  try {
    torch::set_num_threads(std::max(1, o.torch_threads));
    const fs::path out(o.out), ckpt = out / "checkpoint.pt";
    if (!fs::exists(ckpt)) {
      std::fprintf(stderr, "quadfx-train export: no checkpoint at %s\n", ckpt.string().c_str());
      return 2;
    }
    PolicyOptions oo = o;
    const json cfg = read_train_config(out);
    if (cfg.contains("hidden")) oo.hidden = cfg["hidden"].get<std::string>();
    if (cfg.contains("contact")) oo.contact = cfg["contact"].get<std::string>();
    const std::vector<int> hidden = parse_hidden(oo.hidden);
    LocomotionEnvConfig ec = env_config(oo);
    ec.num_envs = 1;
    LocomotionEnv env(ec);
    OnPolicyRunner runner(env, ppo_config(hidden, oo), oo.seed);
    runner.load(ckpt.string());
    return export_policy(runner, oo, hidden);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "quadfx-train export: %s\n", e.what());
    return 1;
  }
}

// -------------------------------------------------------------------------------------------
namespace {

struct EstimatorNetImpl : torch::nn::Module {
  EstimatorNetImpl(int in, int hidden) {
    lstm = register_module("lstm", torch::nn::LSTM(torch::nn::LSTMOptions(in, hidden).batch_first(true)));
    head = register_module("head", torch::nn::Linear(hidden, 1));
  }
  // x [B, T, in] (normalised); returns [B, T] and the new state.
  std::pair<torch::Tensor, std::tuple<torch::Tensor, torch::Tensor>> forward(
      const torch::Tensor& x, const std::tuple<torch::Tensor, torch::Tensor>& state) {
    auto [y, st] = lstm->forward(x, state);
    return {head->forward(y).squeeze(-1), st};
  }
  torch::nn::LSTM lstm{nullptr};
  torch::nn::Linear head{nullptr};
};
TORCH_MODULE(EstimatorNet);

constexpr double kMuOffset = 0.65, kMuScale = 0.6;  // mu = offset + scale * net

struct EstimatorData {
  torch::Tensor x;     // [E, T, kEstimatorInputSize] raw
  torch::Tensor mu;    // [E, T]
  torch::Tensor mask;  // [E, T] 1 where valid (before any fall)
  torch::Tensor after_switch;  // [E, T] 1 within kSwitchWindowS of a floor switch (not the first floor)
};

/// The settling time the issue asks of the estimate after a switch of floor: the validation
/// error over the samples this long after a switch is printed beside the others.
constexpr double kSwitchWindowS = 1.5;

/// Floors of the rollouts: effective mu 0.05 .. 1.25, 75 % `multiply`; `low_share` of those
/// `multiply` floors from the slippery end (0.05 .. 0.5, where the decision layer acts), the
/// rest uniform. Each env switches floor at random times, `switch_every_s` apart on average
/// (exponential gaps).
EstimatorData collect_estimator_data(OnPolicyRunner& runner, LocomotionEnv& env, int steps, std::mt19937_64& rng,
                                     float low_share, float switch_every_s) {
  const int n = env.num_envs();
  const int w = fw::kEstimatorInputSize;
  std::vector<float> obs(static_cast<size_t>(n) * env.obs_dim()), cobs(static_cast<size_t>(n) * env.critic_obs_dim()),
      rew(n), act(static_cast<size_t>(n) * env.act_dim());
  std::vector<std::uint8_t> d(n), to(n);
  std::uniform_real_distribution<float> U(0.0f, 1.0f);
  auto pick_floor = [&](int i) {
    const bool multiply = U(rng) < 0.75f;
    const auto mode = multiply ? sim::CombineMode::Multiply : sim::CombineMode::Average;
    const bool slippery = multiply && U(rng) < low_share;
    const float lo = multiply ? 0.05f : 0.525f, hi = slippery ? 0.5f : 1.25f;
    const float mu_eff = lo + (hi - lo) * U(rng);
    env.set_floor(i, mode, LocomotionEnv::ground_mu_for_effective(mode, mu_eff));
  };
  for (int i = 0; i < n; ++i) pick_floor(i);
  env.reset_all(obs.data(), cobs.data());
  std::exponential_distribution<float> gap(1.0f / (switch_every_s * static_cast<float>(fw::Rates::kPolicyHz)));
  std::vector<int> next_switch(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) next_switch[i] = 1 + static_cast<int>(gap(rng));
  auto x = torch::zeros({n, steps, w});
  auto mu = torch::zeros({n, steps});
  auto mask = torch::ones({n, steps});
  auto after_switch = torch::zeros({n, steps});
  auto xa = x.accessor<float, 3>();
  auto ma = mu.accessor<float, 2>();
  auto ka = mask.accessor<float, 2>();
  auto sa = after_switch.accessor<float, 2>();
  const int window = static_cast<int>(kSwitchWindowS * fw::Rates::kPolicyHz);
  std::vector<int> last_switch(static_cast<size_t>(n), -window - 1);
  std::vector<bool> dead(n, false);
  for (int t = 0; t < steps; ++t) {
    for (int i = 0; i < n; ++i) {
      const float* in = env.estimator_input(i);
      for (int k = 0; k < w; ++k) xa[i][t][k] = in[k];
      ma[i][t] = env.effective_mu(i);
      if (dead[i]) ka[i][t] = 0.0f;
      if (t - last_switch[i] <= window) sa[i][t] = 1.0f;
    }
    const auto o = torch::from_blob(obs.data(), {n, env.obs_dim()}).clone();
    const auto a = runner.act_inference(o).contiguous();
    std::copy(a.data_ptr<float>(), a.data_ptr<float>() + act.size(), act.begin());
    env.step(act.data(), obs.data(), cobs.data(), rew.data(), d.data(), to.data());
    for (int i = 0; i < n; ++i) {
      if (d[i]) dead[i] = true;  // the env was reset: the rest of its stream is another episode
      if (t >= next_switch[i]) {
        pick_floor(i);
        last_switch[i] = t + 1;  // sample t + 1 is the first on the new floor
        next_switch[i] = t + 1 + static_cast<int>(gap(rng));
      }
    }
  }
  return {x, mu, mask, after_switch};
}

}  // namespace

int run_estimator(const EstimatorOptions& o) {
  try {
    torch::set_num_threads(std::max(1, o.torch_threads));
    torch::manual_seed(o.seed);
    const fs::path ckpt(o.policy_checkpoint);
    if (!fs::exists(ckpt)) {
      std::fprintf(stderr, "quadfx-train estimator: policy checkpoint %s not found (run quadfx-train policy first)\n",
                   ckpt.string().c_str());
      return 2;
    }
    if (o.hidden <= 0 || o.hidden > 64) {
      std::fprintf(stderr, "quadfx-train estimator: --hidden %d outside 1..64\n", o.hidden);
      return 2;
    }
    PolicyOptions po;
    po.contact = o.contact;
    policy_shape(ckpt, po.hidden, po.contact);
    const std::vector<int> hidden = parse_hidden(po.hidden);
    const int steps = o.rollout_seconds * fw::Rates::kPolicyHz;

    LocomotionEnvConfig ec;
    ec.num_envs = o.envs;
    ec.threads = o.threads;
    ec.seed = o.seed + 4242;
    ec.contact = parse_contact(po.contact);
    ec.episode_s = static_cast<float>(o.rollout_seconds) + 5.0f;  // no time-outs inside a rollout
    ec.resample_s = 4.0f;
    ec.curriculum = false;
    // The CoM commands stay independent of the floor (no CoM cue): the command is an estimator
    // input, and rollouts whose CoM followed the friction taught the LSTM to read mu from it; in
    // closed loop a low CoM then held the estimate low on a grippy floor (measured: two of five
    // 0.2 -> 1.0 switches never settled).
    LocomotionEnv env(ec);
    OnPolicyRunner runner(env, ppo_config(hidden, po), o.seed);
    // A checkpoint also restores the curriculum level the policy reached; an export trained
    // through every level (the committed weights) has none: the requested level is used.
    if (is_export(ckpt)) env.set_level(static_cast<int>(command_curriculum().size()) - 1);
    load_policy(runner, ckpt);
    env.set_level(std::min(env.level(), o.level));
    std::printf("quadfx-train estimator: policy %s (level %d), %d envs x %d rounds x %d steps\n",
                ckpt.string().c_str(), env.level(), o.envs, o.rollouts, steps);

    std::mt19937_64 rng(o.seed);
    std::vector<EstimatorData> rounds;
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < o.rollouts + 1; ++r) rounds.push_back(collect_estimator_data(runner, env, steps, rng, o.low_mu_share,
                                                                            o.switch_every_s));
    const double collect_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EstimatorData val = rounds.back();
    rounds.pop_back();
    std::printf("collected %d x %d x %d samples in %.1f s\n", o.rollouts, o.envs, steps, collect_s);

    // Input normalisation from the training data (valid samples).
    const int w = fw::kEstimatorInputSize;
    auto all_x = torch::cat(std::vector<torch::Tensor>{rounds[0].x.reshape({-1, w})}, 0);
    for (size_t r = 1; r < rounds.size(); ++r) all_x = torch::cat({all_x, rounds[r].x.reshape({-1, w})}, 0);
    const auto in_mean = all_x.mean(0);
    const auto in_std = all_x.std(0).clamp_min(1e-2);
    auto norm = [&](const torch::Tensor& x) { return ((x - in_mean) / in_std).clamp(-5.0, 5.0); };

    EstimatorNet net(w, o.hidden);
    torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(o.lr));
    const int chunks = steps / o.seq_len;
    auto zero_state = [&](int b) {
      return std::make_tuple(torch::zeros({1, b, o.hidden}), torch::zeros({1, b, o.hidden}));
    };
    auto evaluate = [&](const EstimatorData& d) {
      torch::NoGradGuard ng;
      auto st = zero_state(o.envs);
      auto [y, s2] = net->forward(norm(d.x), st);
      (void)s2;
      const auto mu_hat = kMuOffset + kMuScale * y;
      const auto err = (mu_hat - d.mu).abs() * d.mask;
      // after 2 s of each run
      const auto late = d.mask.clone();
      late.slice(1, 0, 2 * fw::Rates::kPolicyHz).zero_();
      const auto switched = d.mask * d.after_switch;
      return std::make_tuple((err.sum() / d.mask.sum()).item<double>(),
                             ((err * late).sum() / late.sum().clamp_min(1.0)).item<double>(),
                             ((err * switched).sum() / switched.sum().clamp_min(1.0)).item<double>());
    };
    for (int epoch = 0; epoch < o.epochs; ++epoch) {
      // Cosine decay from lr to lr / 10: the last epochs refine instead of jumping around.
      const double progress = o.epochs > 1 ? static_cast<double>(epoch) / (o.epochs - 1) : 1.0;
      const double lr_now = o.lr * (0.1 + 0.9 * 0.5 * (1.0 + std::cos(3.14159265358979 * progress)));
      for (auto& group : opt.param_groups())
        static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr_now);
      double loss_sum = 0;
      int n_loss = 0;
      for (const EstimatorData& d : rounds) {
        auto st = zero_state(o.envs);
        const auto xn = norm(d.x);
        for (int c = 0; c < chunks; ++c) {
          const auto xs = xn.slice(1, c * o.seq_len, (c + 1) * o.seq_len);
          const auto mus = d.mu.slice(1, c * o.seq_len, (c + 1) * o.seq_len);
          const auto ys = (mus - kMuOffset) / kMuScale;
          const auto ms = d.mask.slice(1, c * o.seq_len, (c + 1) * o.seq_len);
          auto [y, st2] = net->forward(xs, st);
          // Slippery floors weigh more (1 + w at mu 0, 1 from mu 0.5 up): the decision layer acts
          // on them, and on grippy floors the friction is not observable anyway.
          const auto wts = ms * (1.0 + o.low_mu_weight * ((0.5 - mus) / 0.5).clamp(0.0, 1.0));
          auto loss = ((y - ys).pow(2) * wts).sum() / wts.sum().clamp_min(1.0);
          if (o.smooth_weight > 0.0) {
            // The estimate's step-to-step change, on pairs of valid samples: the gait cycle makes
            // the input ripple, the friction under the robot does not.
            const auto dy = y.slice(1, 1) - y.slice(1, 0, -1);
            const auto mp = ms.slice(1, 1) * ms.slice(1, 0, -1);
            loss = loss + o.smooth_weight * (dy.pow(2) * mp).sum() / mp.sum().clamp_min(1.0);
          }
          opt.zero_grad();
          loss.backward();
          torch::nn::utils::clip_grad_norm_(net->parameters(), 1.0);
          opt.step();
          st = std::make_tuple(std::get<0>(st2).detach(), std::get<1>(st2).detach());
          loss_sum += loss.item<double>();
          ++n_loss;
        }
      }
      if (epoch % 5 == 4 || epoch == o.epochs - 1) {
        const auto [mae, mae_late, mae_switch] = evaluate(val);
        std::printf("epoch %3d/%d | lr %.1e | train loss %.5f | validation |mu_hat - mu| %.4f (after 2 s: %.4f, "
                    "1.5 s after a switch: %.4f)\n",
                    epoch + 1, o.epochs, lr_now, loss_sum / std::max(1, n_loss), mae, mae_late, mae_switch);
        std::fflush(stdout);
      }
    }

    // Check against the estimator targets: trot 1.0 m/s, `multiply`, fixed floors
    // (mean estimate after 2 s) and a switch 1.0 -> 0.2 at 5 s (time to get within 0.1).
    {
      torch::NoGradGuard ng;
      // Fixed floors, then two switching ones: 1.0 -> 0.2 and 0.2 -> 1.0 at 5 s.
      const std::vector<float> mus = {0.1f, 0.2f, 0.3f, 0.5f, 0.8f, 1.0f, 1.0f, 0.2f};
      constexpr int kSwitching = 2;
      const int ne = static_cast<int>(mus.size());
      LocomotionEnvConfig tc = ec;
      tc.num_envs = ne;
      tc.seed = o.seed + 99;
      tc.ranges.added_mass_min_kg = tc.ranges.added_mass_max_kg = 0.0f;
      LocomotionEnv te(tc);
      fw::Commands c;
      c.vx_mps = 1.0f;
      for (int i = 0; i < ne; ++i) {
        te.set_fixed_commands(i, c);
        te.set_floor(i, sim::CombineMode::Multiply, mus[i]);
      }
      const int T = 10 * fw::Rates::kPolicyHz, t_switch = 5 * fw::Rates::kPolicyHz;
      std::vector<float> obs(static_cast<size_t>(ne) * te.obs_dim()), cobs(static_cast<size_t>(ne) * te.critic_obs_dim()),
          rew(ne), act(static_cast<size_t>(ne) * te.act_dim());
      std::vector<std::uint8_t> d(ne), to(ne);
      te.reset_all(obs.data(), cobs.data());
      auto xs = torch::zeros({ne, T, w});
      auto xa = xs.accessor<float, 3>();
      int falls = 0;
      for (int t = 0; t < T; ++t) {
        for (int i = 0; i < ne; ++i) {
          const float* in = te.estimator_input(i);
          for (int k = 0; k < w; ++k) xa[i][t][k] = in[k];
        }
        const auto a = runner.act_inference(torch::from_blob(obs.data(), {ne, te.obs_dim()})).contiguous();
        std::copy(a.data_ptr<float>(), a.data_ptr<float>() + act.size(), act.begin());
        te.step(act.data(), obs.data(), cobs.data(), rew.data(), d.data(), to.data());
        for (int i = 0; i < ne; ++i) falls += d[i] && !to[i];
        if (t == t_switch) {
          te.set_floor(ne - 2, sim::CombineMode::Multiply, 0.2f);
          te.set_floor(ne - 1, sim::CombineMode::Multiply, 1.0f);
        }
      }
      auto st = zero_state(ne);
      auto [y, s2] = net->forward(norm(xs), st);
      (void)s2;
      const auto mu_hat = (kMuOffset + kMuScale * y).contiguous();
      auto ma = mu_hat.accessor<float, 2>();
      std::printf("estimator check (trot 1.0 m/s, multiply, %d falls):\n", falls);
      for (int i = 0; i + kSwitching < ne; ++i) {
        double m = 0;
        for (int t = 2 * fw::Rates::kPolicyHz; t < T; ++t) m += ma[i][t];
        m /= (T - 2 * fw::Rates::kPolicyHz);
        std::printf("  mu %.2f: mean estimate after 2 s %.3f (error %+.3f)\n", mus[i], m, m - mus[i]);
      }
      // Settled: from then on within 0.1 of a low floor (<= 0.3), or >= 0.5 on a high one (>= 0.8),
      // the same acceptance as the fixed floors.
      auto settle_time = [&](int i, float mu_after) {
        auto ok_at = [&](int u) {
          return mu_after <= 0.3f ? std::fabs(ma[i][u] - mu_after) <= 0.1f : ma[i][u] >= 0.5f;
        };
        for (int t = t_switch + 1; t < T; ++t) {
          bool ok = true;
          for (int u = t; u < T && ok; ++u) ok = ok_at(u);
          if (ok) return std::to_string((t - t_switch) * 0.02).substr(0, 4) + " s";
        }
        return std::string("never (within 5 s)");
      };
      std::printf("  switch 1.0 -> 0.2 at 5 s: estimate before %.3f, settles (within 0.1) after %s\n",
                  ma[ne - 2][t_switch - 1], settle_time(ne - 2, 0.2f).c_str());
      std::printf("  switch 0.2 -> 1.0 at 5 s: estimate before %.3f, settles (>= 0.5) after %s\n",
                  ma[ne - 1][t_switch - 1], settle_time(ne - 1, 1.0f).c_str());
    }

    // Export: nn.LSTM names under "lstm.", the head as "head.", input normalisation tensors.
    const fs::path dir = o.export_dir.empty() ? fs::path(o.out) / "export" : fs::path(o.export_dir);
    fs::create_directories(dir);
    std::map<std::string, cg::Tensor> tensors;
    for (const auto& item : net->named_parameters()) tensors[item.key()] = to_cg(item.value());
    tensors["input_mean"] = to_cg(in_mean);
    tensors["input_std"] = to_cg(in_std);
    const std::map<std::string, std::string> meta{{"generator", "quadfx-train estimator"},
                                                  {"policy", ckpt.filename().string()},
                                                  {"seed", std::to_string(o.seed)},
                                                  {"epochs", std::to_string(o.epochs)}};
    const std::string wname = o.name + ".safetensors", cname = o.name + ".calib.safetensors";
    cg::write_safetensors((dir / wname).string(), tensors, meta);
    const int cal_seqs = std::min(16, o.envs), cal_len = std::min(steps, 200);
    cg::write_safetensors((dir / cname).string(),
                          {{"inputs", to_cg(val.x.slice(0, 0, cal_seqs).slice(1, 0, cal_len))}}, meta);
    json spec;
    spec["name"] = o.name;
    spec["comment"] = "LSTM friction estimator (effective coefficient from proprioception), trained "
                      "supervised on rollouts of the policy over randomised and switching floors";
    spec["weights"] = wname;
    spec["calibration"] = cname;
    spec["input_size"] = w;
    spec["weight_bits"] = 16;
    spec["headroom"] = 1.25;
    spec["input"] = {{"mean", "input_mean"}, {"std", "input_std"}, {"clip", 5.0}};
    spec["lstm"] = {{"prefix", "lstm"}, {"hidden_size", o.hidden}};
    spec["mlp"] = {{"layers", json::array({{{"weight", "head.weight"}, {"bias", "head.bias"}, {"activation", "none"}}})}};
    spec["output"] = {{"scale", kMuScale}, {"offset", kMuOffset}};
    const fs::path spec_path = dir / (o.name + ".spec.json");
    write_json_atomic(spec_path, spec);
    std::printf("exported %s, %s, %s\n", (dir / wname).string().c_str(), (dir / cname).string().c_str(),
                spec_path.string().c_str());
    return run_codegen(codegen_exe(o.codegen_exe), spec_path, o.codegen_out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "quadfx-train estimator: %s\n", e.what());
    return 1;
  }
}

// -------------------------------------------------------------------------------------------
int run_eval(const EvalOptions& o) {
  try {
    torch::set_num_threads(1);
    const fs::path ckpt(o.policy_checkpoint);
    if (!fs::exists(ckpt)) {
      std::fprintf(stderr, "quadfx-train eval: policy checkpoint %s not found\n", ckpt.string().c_str());
      return 2;
    }
    fw::Gait gait;
    if (!fw::parse_gait(o.gait.c_str(), &gait)) {
      std::fprintf(stderr, "quadfx-train eval: unknown gait '%s' (pronk, trot, pace, bound)\n", o.gait.c_str());
      return 2;
    }
    sim::CombineMode mode;
    if (!sim::parse_combine_mode(o.combine, mode)) {
      std::fprintf(stderr, "quadfx-train eval: --combine '%s' is not average or multiply\n", o.combine.c_str());
      return 2;
    }
    PolicyOptions po;
    policy_shape(ckpt, po.hidden, po.contact);
    LocomotionEnvConfig ec;
    ec.num_envs = o.envs;
    ec.threads = o.threads;
    ec.seed = o.seed;
    ec.contact = parse_contact(po.contact);
    ec.episode_s = o.seconds + 1.0f;
    ec.resample_s = 1e6f;
    ec.curriculum = false;
    ec.ranges.added_mass_min_kg = ec.ranges.added_mass_max_kg = 0.0f;
    ec.ranges.motor_strength_min = ec.ranges.motor_strength_max = 1.0f;
    LocomotionEnv env(ec);
    OnPolicyRunner runner(env, ppo_config(parse_hidden(po.hidden), po), o.seed);
    load_policy(runner, ckpt);
    fw::Commands c;
    c.vx_mps = o.vx;
    c.vy_mps = o.vy;
    c.wz_rad_s = o.wz;
    c.gait = gait;
    c.freq_hz = o.freq;
    c.com_height_offset_m = o.com;
    c.swing_height_m = o.swing;
    for (int i = 0; i < o.envs; ++i) {
      env.set_fixed_commands(i, c);
      env.set_floor(i, mode, o.mu);
    }
    const int n = o.envs;
    std::vector<float> obs(static_cast<size_t>(n) * env.obs_dim()), cobs(static_cast<size_t>(n) * env.critic_obs_dim()),
        rew(n), act(static_cast<size_t>(n) * env.act_dim());
    std::vector<std::uint8_t> d(n), to(n);
    env.reset_all(obs.data(), cobs.data());
    const int steps = static_cast<int>(o.seconds * fw::Rates::kPolicyHz);
    std::vector<double> vx(n, 0), vy(n, 0), wz(n, 0);
    std::vector<int> cnt(n, 0), falls(n, 0);
    std::vector<bool> dead(n, false);
    for (int t = 0; t < steps; ++t) {
      const auto a = runner.act_inference(torch::from_blob(obs.data(), {n, env.obs_dim()})).contiguous();
      std::copy(a.data_ptr<float>(), a.data_ptr<float>() + act.size(), act.begin());
      env.step(act.data(), obs.data(), cobs.data(), rew.data(), d.data(), to.data());
      for (int i = 0; i < n; ++i) {
        if (d[i] && !to[i] && !dead[i]) {
          falls[i] = 1;
          dead[i] = true;
        }
        if (dead[i] || t < 2 * fw::Rates::kPolicyHz) continue;  // skip the first 2 s
        const auto& gt = env.truth(i);
        vx[i] += gt.base_lin_vel_yaw_mps[0];
        vy[i] += gt.base_lin_vel_yaw_mps[1];
        wz[i] += gt.base_omega_yaw_rad_s[2];
        ++cnt[i];
      }
    }
    double svx = 0, svy = 0, swz = 0;
    int sc = 0, sf = 0;
    for (int i = 0; i < n; ++i) {
      if (cnt[i] > 0) {
        svx += vx[i] / cnt[i];
        svy += vy[i] / cnt[i];
        swz += wz[i] / cnt[i];
        ++sc;
      }
      sf += falls[i];
    }
    std::printf("eval %s %s vx %.2f vy %.2f wz %.2f f %.1f mu %.2f (%s): speed %.3f m/s, vy %.3f, wz %.3f, falls %d/%d (%.0f s, first 2 s skipped)\n",
                ckpt.string().c_str(), o.gait.c_str(), o.vx, o.vy, o.wz, o.freq, o.mu, o.combine.c_str(),
                sc ? svx / sc : 0.0, sc ? svy / sc : 0.0, sc ? swz / sc : 0.0, sf, n, o.seconds);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "quadfx-train eval: %s\n", e.what());
    return 1;
  }
}

}  // namespace quadfx::train
