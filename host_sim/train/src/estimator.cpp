// quadfx-train estimator: the LSTM friction estimator, trained supervised on rollouts of a
// policy over randomised and switching floors, checked, exported and generated. LibTorch
// translation unit.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <tuple>

#include "quadfx/codegen/spec.hpp"
#include "quadfx/fw/observation.hpp"
#include "quadfx/fw/policy_core.hpp"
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

struct EstimatorData {
  torch::Tensor x;     // [E, T, kEstimatorInputSize] raw
  torch::Tensor mu;    // [E, T]
  torch::Tensor mask;  // [E, T] 1 where valid (before any fall)
  torch::Tensor after_switch;  // [E, T] 1 within kSwitchWindowS of a floor switch (not the first floor)
};

/// The settling time the estimator targets ask of the estimate after a switch of floor: the validation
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
    set_compute_threads(o.torch_threads);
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
    ec.ranges.latency_max_steps = o.latency_max_steps;
    ec.ranges.sensor_noise_prob = o.noise_prob;
    ec.heading_gain = fw::PolicyConfig{}.heading_gain;  // as the board runs the policy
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
    const int cal_seqs = std::min(16, o.envs), cal_len = std::min(steps, 200);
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
