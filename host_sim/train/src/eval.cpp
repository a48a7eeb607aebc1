// quadfx-train eval: a trained policy (float, deterministic) under fixed commands, measured with
// the simulator's metrics. LibTorch translation unit.
#include <algorithm>
#include <cstdio>
#include <vector>

#include "quadfx/fw/gait.hpp"
#include "quadfx/fw/policy_core.hpp"
#include "quadfx/sim/metrics.hpp"
#include "trainer_common.hpp"

namespace quadfx::train {

int run_eval(const EvalOptions& o) {
  try {
    set_compute_threads(1);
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
    if (o.motor_strength_min > o.motor_strength_max) {
      std::fprintf(stderr, "quadfx-train eval: --motor-strength-min %g is above --motor-strength-max %g\n",
                   static_cast<double>(o.motor_strength_min), static_cast<double>(o.motor_strength_max));
      return 2;
    }
    ec.ranges.motor_strength_min = o.motor_strength_min;
    ec.ranges.motor_strength_max = o.motor_strength_max;
    ec.heading_gain = o.heading_gain >= 0.0f ? o.heading_gain : fw::PolicyConfig{}.heading_gain;
    ec.stagger_episodes = false;  // every robot's episode starts at t = 0 and outlasts the run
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
    // The simulator's metrics (quadfx/sim/metrics.hpp) over each robot's episode, every control
    // period, the first 2 s skipped: the figures quadfx-sim run reports, on the float policy.
    sim::MetricsConfig mc;
    mc.fall_height_m = sim::WorldConfig{}.fall_height_m;
    mc.fall_angle_rad = sim::WorldConfig{}.fall_angle_rad;
    env.enable_metrics(mc);
    const int n = o.envs;
    std::vector<float> obs(static_cast<size_t>(n) * env.obs_dim()), cobs(static_cast<size_t>(n) * env.critic_obs_dim()),
        rew(n), act(static_cast<size_t>(n) * env.act_dim());
    std::vector<std::uint8_t> d(n), to(n);
    env.reset_all(obs.data(), cobs.data());
    const int steps = static_cast<int>(o.seconds * fw::Rates::kPolicyHz);
    for (int t = 0; t < steps; ++t) {
      const auto a = runner.act_inference(torch::from_blob(obs.data(), {n, env.obs_dim()})).contiguous();
      std::copy(a.data_ptr<float>(), a.data_ptr<float>() + act.size(), act.begin());
      env.step(act.data(), obs.data(), cobs.data(), rew.data(), d.data(), to.data());
    }
    std::vector<sim::Summary> runs;
    for (int i = 0; i < n; ++i) runs.push_back(env.metrics_summary(i));
    const sim::PooledSummary p = sim::pool_summaries(runs.data(), n);
    const sim::Summary& s = p.pooled;
    std::printf("eval %s %s vx %.2f vy %.2f wz %.2f f %.1f mu %.2f (%s), %d robots x %.0f s (first 2 s skipped): "
                "speed %.3f m/s (std over robots %.3f), tracking rms vx %.3f vy %.3f wz %.3f, slip %.3f +- %.3f cm, "
                "falls %d; world frame: progress %.1f %%, heading drift %.1f deg (mean |.| %.1f), lateral drift %.2f m, "
                "contact agreement %.3f\n",
                ckpt.string().c_str(), o.gait.c_str(), o.vx, o.vy, o.wz, o.freq, o.mu, o.combine.c_str(), n, o.seconds,
                s.speed_mps, p.speed_std_over_runs_mps, s.vx_error_rms_mps, s.vy_error_rms_mps,
                s.yaw_rate_error_rms_rad_s, s.slip_cm_mean, s.slip_cm_std, s.falls, s.progress_pct,
                s.heading_drift_deg, s.heading_drift_abs_deg, s.lateral_drift_m, s.contact_agreement);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "quadfx-train eval: %s\n", e.what());
    return 1;
  }
}

}  // namespace quadfx::train
