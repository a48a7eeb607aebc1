// quadfx-train policy / export: PPO on the locomotion env, checkpoints, the export
// (safetensors + spec + calibration set) and codegen. LibTorch translation unit.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "quadfx/codegen/spec.hpp"
#include "quadfx/fw/observation.hpp"
#include "quadfx/fw/reference_controller.hpp"
#include "quadfx/sim/controllers.hpp"
#include "trainer_common.hpp"

namespace quadfx::train {
namespace {

/// An option left unset is null in train_config.json.
json or_null(const std::optional<float>& v) { return v ? json(*v) : json(nullptr); }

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

  cg::ModelSpec spec;
  spec.name = o.name;
  spec.comment = "locomotion policy (PPO, residual over the reference gait, contact " + o.contact + "), " +
                 std::to_string(runner.iteration()) + " iterations, " + std::to_string(runner.total_steps()) +
                 " samples; output = action before PolicyCore::apply (clip 3, scale 0.25 rad there)";
  spec.weights = wname;
  spec.calibration = cname;
  spec.input_size = fw::kPolicyObsSize;
  spec.input_mean.tensor = "obs_normalizer.mean";
  spec.input_std.tensor = "obs_normalizer.std";
  spec.input_clip = kObsClip;
  spec.mlp_prefix = "actor";
  for (size_t l = 0; l <= hidden.size(); ++l) {  // nn.Sequential: Linear at 0, 2, 4, ..., ELU between
    cg::DenseSpec d;
    d.index = static_cast<int>(2 * l);
    d.weight = "actor." + std::to_string(2 * l) + ".weight";
    d.bias = "actor." + std::to_string(2 * l) + ".bias";
    d.activation = l < hidden.size() ? cg::Activation::Elu : cg::Activation::None;
    spec.mlp.push_back(d);
  }
  const fs::path spec_path = dir / (o.name + ".spec.json");
  cg::write_spec(spec_path.string(), spec);
  std::printf("exported %s, %s, %s\n", (dir / wname).string().c_str(), (dir / cname).string().c_str(),
              spec_path.string().c_str());
  return run_codegen(codegen_exe(o.codegen_exe), spec_path, o.codegen_out);
}

}  // namespace

// -------------------------------------------------------------------------------------------
int run_policy(const PolicyOptions& o) {
  try {
    set_compute_threads(o.torch_threads);
    // The shards of the run: the MPI job's ranks, or --shards in this process (shards.hpp).
    std::unique_ptr<ShardGroup> group;
    if (const int rc = make_shard_group("policy", o.mpi, o.shards, o.envs, group)) return rc;
    const int shards = group ? group->shards() : 1;
    const int local_shards = group ? group->local_shards() : 1;
    if (o.learner_threads > local_shards || local_shards % o.learner_threads != 0) {
      std::fprintf(stderr,
                   "quadfx-train policy: --learner-threads %d needs a multiple of it as this process's shards "
                   "(--shards; it has %d): each thread computes whole shards\n",
                   o.learner_threads, local_shards);
      return 2;
    }
    const bool root = !group || group->is_root();
    if (!root && std::freopen("/dev/null", "w", stdout) == nullptr) return 1;  // rank 0 reports
    const std::vector<int> hidden = parse_hidden(o.hidden);
    const PpoConfig ppo = ppo_config(hidden, o);
    const fs::path out(o.out);
    const fs::path ckpt = out / "checkpoint.pt", csv = out / "progress.csv", png = out / "reward_curves.png";
    if (o.resume && !fs::exists(ckpt)) {
      std::fprintf(stderr, "quadfx-train: --resume: no %s to continue (drop --resume to start a new run)\n",
                   ckpt.string().c_str());
      return 2;
    }
    if (!o.resume && fs::exists(ckpt)) {
      std::fprintf(stderr, "quadfx-train: %s exists: pass --resume to continue it or choose another --out\n",
                   ckpt.string().c_str());
      return 2;
    }
    try {  // refused before anything is written (the envs apply the same check)
      fw::ReferenceGains gains;
      sim::apply_odometry_options(o.odometry_load_floor_n, o.odometry_load_loops, gains);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "quadfx-train policy: %s\n", e.what());
      return 2;
    }
    fs::create_directories(out);
    json cfg = {{"hidden", join(hidden)}, {"contact", o.contact}, {"seed", o.seed}, {"envs", o.envs},
                {"steps_per_env", ppo.steps_per_env}, {"init_std", ppo.init_std}, {"episode_s", o.episode_s},
                {"tracking_scale", o.tracking_scale}, {"stance_vel_sigma", o.stance_vel_sigma},
                {"stance_airborne_weight", o.stance_airborne_weight}, {"fall_penalty", o.fall_penalty},
                {"velocity_target", o.velocity_target}, {"heading_gain", o.heading_gain},
                {"odometry_load_floor_n", or_null(o.odometry_load_floor_n)},
                {"com_min", or_null(o.com_min)},
                {"odometry_load_loops", o.odometry_load_loops}, {"position_gain", o.position_gain},
                {"position_along_max", or_null(o.position_along_max)},
                {"yaw_sigma", o.yaw_sigma}, {"vel_sigma", o.vel_sigma}, {"entropy_coef", ppo.entropy_coef}, {"mirror_weight", o.mirror_weight},
                {"reward_weights", o.reward_weights}};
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
    LocomotionEnvConfig ec = env_config(o);
    if (group) {  // this process's envs: its consecutive shards of the run's --envs
      const int shard_envs = o.envs / shards;
      ec.num_envs = shard_envs * group->local_shards();
      ec.first_env = shard_envs * group->first_local_shard();
    }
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
    env.set_shards(group.get());
    OnPolicyRunner runner(env, ppo, o.seed, group.get());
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
    if (o.anchor_weight > 0.0f) {
      runner.set_anchor(exported_actor(cg::read_safetensors(o.anchor), hidden, env.obs_dim(), env.act_dim()));
      std::printf("anchor: %s on %s samples on floors of mu >= %g, weight %g\n", o.anchor.c_str(),
                  o.anchor_gaits.c_str(), static_cast<double>(o.anchor_mu_min), static_cast<double>(o.anchor_weight));
    }
    if (shards > 1) cfg["shards"] = shards;
    // Every process has read the run folder before the root writes to it.
    if (group) group->sum(std::vector<std::vector<double>>(static_cast<size_t>(group->local_shards()), {0.0}));
    if (!root) {
      runner.learn(o.iterations, nullptr, ckpt.string(), o.checkpoint_every);
      return 0;
    }
    write_json_atomic(out / "train_config.json", cfg);
    std::printf("quadfx-train policy: %d envs x %d steps, actor %s, contact %s, %d sim threads, %d torch threads",
                o.envs, ppo.steps_per_env, join(hidden).c_str(), o.contact.c_str(), o.threads, o.torch_threads);
    if (group) {
      std::printf(", %d shards (%s)", shards, o.mpi ? "one per MPI rank, threads per rank" : "in this process");
    }
    std::printf("\n");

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
              {"action_std", astd}, {"anchor_loss", it.update.anchor_loss},
              {"mirror_loss", it.update.mirror_loss}, {"policy_s", it.policy_s},
              {"forward_s", it.update.forward_s}, {"backward_s", it.update.backward_s},
              {"optimizer_s", it.update.optimizer_s}, {"kl_s", it.update.kl_s}};
          if (columns.empty()) {
            columns = {"iteration", "samples", "steps_per_s", "collect_s", "learn_s", "mean_return",
                       "mean_episode_len", "mean_step_reward", "kl", "learning_rate", "value_loss",
                       "surrogate_loss", "entropy", "action_std", "anchor_loss", "mirror_loss", "policy_s",
                       "forward_s", "backward_s", "optimizer_s", "kl_s"};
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
    set_compute_threads(o.torch_threads);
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

}  // namespace quadfx::train
