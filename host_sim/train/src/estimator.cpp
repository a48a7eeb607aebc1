// quadfx-train estimator: the LSTM friction estimator, trained supervised on rollouts of a
// policy over randomised and switching floors, checked, exported and generated. LibTorch
// translation unit.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>
#include <tuple>

#include "quadfx/codegen/spec.hpp"
#include "quadfx/fw/observation.hpp"
#include "quadfx/fw/policy_core.hpp"
#include "estimator_data.hpp"
#include "quadfx/train/sharded_gradient.hpp"
#include "trainer_common.hpp"

namespace quadfx::train {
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


/// The options a run's folder was started with (train_config.json), which a --resume must
/// repeat (the rollouts are collected again from them); the checkpoint holds the network, the
/// Adam state and the next epoch.
json estimator_config(const EstimatorOptions& o) {
  return {{"policy", o.policy_checkpoint}, {"envs", o.envs}, {"rounds", o.rollouts}, {"seconds", o.rollout_seconds},
          {"hidden", o.hidden}, {"lr", o.lr}, {"low_mu_weight", o.low_mu_weight},
          {"low_mu_share", o.low_mu_share}, {"switch_every", o.switch_every_s}, {"smooth_weight", o.smooth_weight},
          {"seq_len", o.seq_len}, {"seed", o.seed}, {"level", o.level}, {"latency_max", o.latency_max_steps},
          {"noise_prob", o.noise_prob}, {"shards", o.mpi ? -1 : o.shards}};  // not --epochs: a resume may extend the run
}

}  // namespace

int run_estimator(const EstimatorOptions& o) {
  try {
    set_compute_threads(o.torch_threads);
    torch::manual_seed(o.seed);
    // The shards of the run: the MPI job's ranks, or --shards in this process (shards.hpp).
    std::unique_ptr<ShardGroup> group;
    if (const int rc = make_shard_group("estimator", o.mpi, o.shards, o.envs, group)) return rc;
    const ShardGroup* G = group.get();
    const bool root = !group || group->is_root();
    if (!root && std::freopen("/dev/null", "w", stdout) == nullptr) return 1;  // rank 0 reports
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
    const fs::path out(o.out), state_path = out / "checkpoint.pt", csv = out / "progress.csv";
    if (o.resume != fs::exists(state_path)) {
      std::fprintf(stderr, o.resume ? "quadfx-train estimator: --resume: no %s to continue (drop --resume)\n"
                                    : "quadfx-train estimator: %s exists: pass --resume to continue it or choose another --out\n",
                   state_path.string().c_str());
      return 2;
    }
    const json cfg = estimator_config(o);
    if (o.resume && read_train_config(out) != cfg) {
      std::fprintf(stderr, "quadfx-train estimator: --resume: %s/train_config.json holds other options than this "
                   "command's (%s): rerun with those\n", out.string().c_str(), read_train_config(out).dump().c_str());
      return 2;
    }
    PolicyOptions po;
    po.contact = o.contact;
    policy_shape(ckpt, po.hidden, po.contact);
    const std::vector<int> hidden = parse_hidden(po.hidden);
    const int steps = o.rollout_seconds * fw::Rates::kPolicyHz;

    LocomotionEnvConfig ec;
    const int shard_envs = o.envs / (group ? group->shards() : 1);
    ec.num_envs = group ? shard_envs * group->local_shards() : o.envs;  // this process's envs of the run's
    ec.first_env = group ? shard_envs * group->first_local_shard() : 0;
    ec.threads = o.threads;
    ec.seed = o.seed + 4242;
    ec.contact = parse_contact(po.contact);
    ec.episode_s = static_cast<float>(o.rollout_seconds) + 5.0f;  // no time-outs inside a rollout
    ec.resample_s = 4.0f;
    ec.curriculum = false;
    ec.ranges.latency_max_steps = o.latency_max_steps;
    ec.ranges.sensor_noise_prob = o.noise_prob;
    ec.heading_gain = fw::PolicyConfig{}.heading_gain;  // as the board runs the policy
    // The CoM commands stay independent of the floor (no CoM cue): the command is an estimator
    // input, and rollouts whose CoM followed the friction taught the LSTM to read mu from it; in
    // closed loop a low CoM then held the estimate low on a grippy floor (measured: two of five
    // 0.2 -> 1.0 switches never settled).
    LocomotionEnv env(ec);
    env.set_shards(G);
    const ShardLayout L = shard_layout(env.num_envs(), G);
    const bool sharded = L.shards > 1;
    OnPolicyRunner runner(env, ppo_config(hidden, po), o.seed);  // the policy, for its actions only
    // A checkpoint also restores the curriculum level the policy reached; an export trained
    // through every level (the committed weights) has none: the requested level is used.
    if (is_export(ckpt)) env.set_level(static_cast<int>(command_curriculum().size()) - 1);
    load_policy(runner, ckpt);
    env.set_level(std::min(env.level(), o.level));
    // Every process has read the run folder before the root writes to it.
    if (group) group->sum(std::vector<std::vector<double>>(static_cast<size_t>(L.local_shards), {0.0}));
    if (root) {
      fs::create_directories(out);
      write_json_atomic(out / "train_config.json", cfg);
    }
    std::printf("quadfx-train estimator: policy %s (level %d), %d envs x %d rounds x %d steps", ckpt.string().c_str(),
                env.level(), o.envs, o.rollouts, steps);
    if (group) std::printf(", %d shards (%s)", L.shards, o.mpi ? "one per MPI rank" : "in this process");
    std::printf("\n");

    std::mt19937_64 rng(o.seed);
    std::vector<EstimatorData> rounds;
    CollectTimes ct;
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < o.rollouts + 1; ++r) {
      rounds.push_back(collect_estimator_data(runner, env, L, steps, rng, o.low_mu_share, o.switch_every_s, ct));
    }
    const double collect_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EstimatorData val = rounds.back();
    rounds.pop_back();
    const double round_samples = static_cast<double>(L.n_global) * steps;
    std::printf("collected %d x %d x %d samples in %.1f s (%.0f samples/s; policy %.1f s, env steps %.1f s)\n",
                o.rollouts, o.envs, steps, collect_s, round_samples * (o.rollouts + 1) / collect_s, ct.policy_s, ct.env_s);

    // Input normalisation from the training data; the training rounds are normalised once.
    const int w = fw::kEstimatorInputSize;
    const auto moments = input_moments(rounds, L, G);
    const auto in_mean = moments.first;
    const auto in_std = moments.second.clamp_min(1e-2);
    auto norm = [&](const torch::Tensor& x) { return ((x - in_mean) / in_std).clamp(-5.0, 5.0); };
    for (EstimatorData& d : rounds) d.x = norm(d.x);

    EstimatorNet net(w, o.hidden);
    torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(o.lr));
    int first_epoch = 0;
    if (o.resume) {
      torch::serialize::InputArchive ar, net_ar, opt_ar;
      ar.load_from(state_path.string());
      ar.read("net", net_ar);
      ar.read("optimizer", opt_ar);
      net->load(net_ar);
      opt.load(opt_ar);
      c10::IValue v;
      ar.read("epoch", v);
      first_epoch = static_cast<int>(v.toInt());
      std::printf("resumed %s at epoch %d (the rollouts collected again)\n", state_path.string().c_str(), first_epoch);
    }
    auto save = [&](int next_epoch) {
      torch::serialize::OutputArchive ar, net_ar, opt_ar;
      net->save(net_ar);
      opt.save(opt_ar);
      ar.write("net", net_ar);
      ar.write("optimizer", opt_ar);
      ar.write("epoch", c10::IValue(static_cast<int64_t>(next_epoch)));
      const std::string tmp = state_path.string() + ".tmp";
      ar.save_to(tmp);
      fs::rename(tmp, state_path);
    };
    const int chunks = steps / o.seq_len;
    auto zero_state = [&](int b) {
      return std::make_tuple(torch::zeros({1, b, o.hidden}), torch::zeros({1, b, o.hidden}));
    };
    // Rows of local shard l (all of them with one shard).
    auto rows = [&](const torch::Tensor& t, int l) {
      return sharded ? t.slice(0, static_cast<int64_t>(l) * L.shard_size, static_cast<int64_t>(l + 1) * L.shard_size) : t;
    };
    auto evaluate = [&](const EstimatorData& d) {
      torch::NoGradGuard ng;
      std::vector<std::vector<double>> part(static_cast<size_t>(L.local_shards));
      for (int l = 0; l < L.local_shards; ++l) {
        auto [y, s2] = net->forward(norm(rows(d.x, l)), zero_state(sharded ? L.shard_size : L.n_local));
        (void)s2;
        const auto mask = rows(d.mask, l);
        const auto err = (kMuOffset + kMuScale * y - rows(d.mu, l)).abs() * mask;
        const auto late = mask.clone();  // after 2 s of each run
        late.slice(1, 0, 2 * fw::Rates::kPolicyHz).zero_();
        const auto switched = mask * rows(d.after_switch, l);
        part[static_cast<size_t>(l)] = {err.sum().item<double>(),          mask.sum().item<double>(),
                                        (err * late).sum().item<double>(), late.sum().item<double>(),
                                        (err * switched).sum().item<double>(), switched.sum().item<double>()};
      }
      const std::vector<double> s = G ? G->sum(part) : part[0];
      return std::make_tuple(s[0] / s[1], s[2] / std::max(1.0, s[3]), s[4] / std::max(1.0, s[5]));
    };
    // Loss: squared error weighted by 1 + w at mu 0 .. 1 from mu 0.5 up (the decision layer acts on
    // slippery floors; on grippy ones the friction is not observable anyway), plus the squared
    // step-to-step change of the estimate on pairs of valid samples (the gait makes the input
    // ripple, the friction under the robot does not). Both are means over the run's samples of
    // the chunk: with shards, each shard's sums over the run's weights (`den`, `den_pairs`).
    auto weights = [&](const torch::Tensor& mus, const torch::Tensor& ms) {
      return ms * (1.0 + o.low_mu_weight * ((0.5 - mus) / 0.5).clamp(0.0, 1.0));
    };
    auto pairs = [](const torch::Tensor& ms) { return ms.slice(1, 1) * ms.slice(1, 0, -1); };
    auto chunk = [&](const torch::Tensor& t, int c) { return t.slice(1, c * o.seq_len, (c + 1) * o.seq_len); };
    // The run's weight sums per (round, chunk): data only, summed once.
    std::vector<double> den;
    if (sharded) {
      std::vector<std::vector<double>> part(static_cast<size_t>(L.local_shards));
      for (int l = 0; l < L.local_shards; ++l) {
        for (const EstimatorData& d : rounds) {
          for (int c = 0; c < chunks; ++c) {
            const auto mus = chunk(rows(d.mu, l), c), ms = chunk(rows(d.mask, l), c);
            part[static_cast<size_t>(l)].push_back(weights(mus, ms).sum().item<double>());
            part[static_cast<size_t>(l)].push_back(pairs(ms).sum().item<double>());
          }
        }
      }
      den = G->sum(part);
    }
    ShardedGradient grad(net->parameters(), L.local_shards);
    std::ofstream log;
    if (root) log.open(csv, o.resume ? std::ios::app : std::ios::trunc);
    if (root && !o.resume) log << "epoch,learning_rate,train_loss,val_mae,val_mae_after_2s,val_mae_after_switch,"
                                  "learn_s,forward_s,backward_s,optimizer_s,samples_per_s\n";
    using clock = std::chrono::steady_clock;
    for (int epoch = first_epoch; epoch < o.epochs; ++epoch) {
      const auto te = clock::now();
      double forward_s = 0, backward_s = 0, optimizer_s = 0;
      auto lap = [](clock::time_point& t) {
        const auto now = clock::now();
        const double s = std::chrono::duration<double>(now - t).count();
        t = now;
        return s;
      };
      // Cosine decay from lr to lr / 10: the last epochs refine instead of jumping around.
      const double progress = o.epochs > 1 ? static_cast<double>(epoch) / (o.epochs - 1) : 1.0;
      const double lr_now = o.lr * (0.1 + 0.9 * 0.5 * (1.0 + std::cos(3.14159265358979 * progress)));
      for (auto& group_opts : opt.param_groups())
        static_cast<torch::optim::AdamOptions&>(group_opts.options()).lr(lr_now);
      std::vector<std::vector<double>> loss_sum(static_cast<size_t>(L.local_shards), std::vector<double>(1, 0.0));
      int n_loss = 0;
      for (size_t r = 0; r < rounds.size(); ++r) {
        const EstimatorData& d = rounds[r];
        std::vector<std::tuple<torch::Tensor, torch::Tensor>> st(static_cast<size_t>(L.local_shards),
                                                                 zero_state(sharded ? L.shard_size : L.n_local));
        for (int c = 0; c < chunks; ++c) {
          auto t = clock::now();
          for (int l = 0; l < L.local_shards; ++l) {
            const auto mus = chunk(rows(d.mu, l), c), ms = chunk(rows(d.mask, l), c);
            const auto ys = (mus - kMuOffset) / kMuScale;
            auto [y, st2] = net->forward(chunk(rows(d.x, l), c), st[static_cast<size_t>(l)]);
            // The error term's graph before the smoothness term's: the order in which autograd
            // adds y's gradient parts follows it (one shard: the single process's arithmetic).
            const auto wts = weights(mus, ms);
            const size_t k = 2 * (r * static_cast<size_t>(chunks) + static_cast<size_t>(c));
            auto loss = ((y - ys).pow(2) * wts).sum();
            loss = sharded ? loss / std::max(1.0, den[k]) : loss / wts.sum().clamp_min(1.0);
            if (o.smooth_weight > 0.0) {
              const auto dy = y.slice(1, 1) - y.slice(1, 0, -1);
              const auto mp = pairs(ms);
              const auto smooth = (dy.pow(2) * mp).sum();
              loss = loss + (sharded ? o.smooth_weight * smooth / std::max(1.0, den[k + 1])
                                     : o.smooth_weight * smooth / mp.sum().clamp_min(1.0));
            }
            forward_s += lap(t);
            opt.zero_grad();
            loss.backward();
            if (sharded) grad.keep(l);
            st[static_cast<size_t>(l)] = std::make_tuple(std::get<0>(st2).detach(), std::get<1>(st2).detach());
            loss_sum[static_cast<size_t>(l)][0] += loss.item<double>();
            backward_s += lap(t);
          }
          if (sharded) grad.reduce(*G);  // the run's gradient: the shards' added in shard order
          torch::nn::utils::clip_grad_norm_(net->parameters(), 1.0);
          opt.step();
          optimizer_s += lap(t);
          ++n_loss;
        }
      }
      const double learn_s = std::chrono::duration<double>(clock::now() - te).count();
      const double train_loss = (G ? G->sum(loss_sum)[0] : loss_sum[0][0]) / std::max(1, n_loss);
      const double samples_per_s = round_samples * static_cast<double>(rounds.size()) / learn_s;
      const bool report = epoch % 5 == 4 || epoch == o.epochs - 1;
      std::string val_cols = ",,";
      if (report) {
        const auto [mae, mae_late, mae_switch] = evaluate(val);
        std::printf("epoch %3d/%d | lr %.1e | train loss %.5f | validation |mu_hat - mu| %.4f (after 2 s: %.4f, "
                    "1.5 s after a switch: %.4f) | learn %.1f s/epoch (forward %.1f, backward %.1f, optimizer %.1f), "
                    "%.0f samples/s\n",
                    epoch + 1, o.epochs, lr_now, train_loss, mae, mae_late, mae_switch, learn_s, forward_s, backward_s,
                    optimizer_s, samples_per_s);
        std::fflush(stdout);
        char buf[96];
        std::snprintf(buf, sizeof buf, "%.9g,%.9g,%.9g", mae, mae_late, mae_switch);
        val_cols = buf;
      }
      if (root) {
        char buf[256];
        std::snprintf(buf, sizeof buf, "%d,%.9g,%.12g,%s,%.4f,%.4f,%.4f,%.4f,%.1f\n", epoch + 1, lr_now, train_loss,
                      val_cols.c_str(), learn_s, forward_s, backward_s, optimizer_s, samples_per_s);
        log << buf;
        log.flush();
        if ((epoch + 1) % o.checkpoint_every == 0 || epoch + 1 == o.epochs) save(epoch + 1);
      }
    }
    if (root) log.close();

    if (!root) return 0;  // rank 0 checks, exports and generates
    // Check against the estimator targets (measure_targets.py): trot 1.0 m/s, `multiply`, fixed floors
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
    const int cal_seqs = std::min(16, L.shard_size), cal_len = std::min(steps, 200);
    cg::write_safetensors((dir / cname).string(),
                          {{"inputs", to_cg(val.x.slice(0, 0, cal_seqs).slice(1, 0, cal_len))}}, meta);
    cg::ModelSpec spec;
    spec.name = o.name;
    spec.comment = "LSTM friction estimator (effective coefficient from proprioception), trained "
                   "supervised on rollouts of the policy over randomised and switching floors";
    spec.weights = wname;
    spec.calibration = cname;
    spec.input_size = w;
    spec.input_mean.tensor = "input_mean";
    spec.input_std.tensor = "input_std";
    spec.input_clip = 5.0;
    cg::LstmSpec rec;
    rec.prefix = "lstm";
    rec.hidden_size = o.hidden;
    spec.lstm = rec;
    cg::DenseSpec head;
    head.weight = "head.weight";
    head.bias = "head.bias";
    spec.mlp.push_back(head);
    spec.output_scale.values = {kMuScale};
    spec.output_offset.values = {kMuOffset};
    const fs::path spec_path = dir / (o.name + ".spec.json");
    cg::write_spec(spec_path.string(), spec);
    std::printf("exported %s, %s, %s\n", (dir / wname).string().c_str(), (dir / cname).string().c_str(),
                spec_path.string().c_str());
    return run_codegen(codegen_exe(o.codegen_exe), spec_path, o.codegen_out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "quadfx-train estimator: %s\n", e.what());
    return 1;
  }
}

}  // namespace quadfx::train
