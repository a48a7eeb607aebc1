// quadfx-train: trains the execution layer (PPO policy) and the decision layer (LSTM friction
// estimator), exports them (safetensors + model spec + calibration set) and runs quadfx-codegen.
#include <CLI/CLI.hpp>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "quadfx/fw/policy_core.hpp"
#include "quadfx/train/app.hpp"
#include "quadfx/train/locomotion_env.hpp"
#include "recipe_stages.hpp"
#include "trainer_common.hpp"

namespace {

// Runs the env with Gaussian actions (std 0 = the reference gait) and prints the reward terms.
int probe(int envs, int steps, float std_dev, int level, int threads, unsigned seed, float fixed_vx,
          float fixed_mu) {
  using namespace quadfx::train;
  LocomotionEnvConfig c;
  c.num_envs = envs;
  c.threads = threads;
  c.start_level = level;
  c.curriculum = false;
  c.seed = seed;
  if (const char* v = std::getenv("PROBE_COM")) c.ranges.com_offset_min_m = c.ranges.com_offset_max_m = std::strtof(v, nullptr);
  if (const char* v = std::getenv("PROBE_SWING")) c.ranges.swing_min_m = c.ranges.swing_max_m = std::strtof(v, nullptr);
  LocomotionEnv env(c);
  for (int i = 0; i < envs; ++i) {
    if (fixed_vx > -10.0f) {
      quadfx::fw::Commands cmd;
      cmd.vx_mps = fixed_vx;
      env.set_fixed_commands(i, cmd);
    }
    if (fixed_mu > 0.0f) env.set_floor(i, quadfx::sim::CombineMode::Multiply, fixed_mu);
  }
  std::vector<float> obs(envs * env.obs_dim()), cobs(envs * env.critic_obs_dim()), rew(envs),
      act(envs * env.act_dim());
  std::vector<std::uint8_t> d(envs), to(envs);
  env.reset_all(obs.data(), cobs.data());
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, std_dev > 0 ? std_dev : 1.0f);
  for (int t = 0; t < steps; ++t) {
    for (float& a : act) a = std_dev > 0 ? n(rng) : 0.0f;
    env.step(act.data(), obs.data(), cobs.data(), rew.data(), d.data(), to.data());
  }
  for (const auto& kv : env.take_log()) std::printf("%-28s %.6f\n", kv.first.c_str(), kv.second);
  return 0;
}

// A number within [lo, hi]: CLI::Range lets NaN through (every comparison with it is false).
CLI::Validator range(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0' || !std::isfinite(v)) return "'" + text + "' is not a finite number";
        if (v < lo || v > hi) return "Value " + text + " not in range " + CLI::detail::to_string(lo) + " to " + CLI::detail::to_string(hi);
        return {};
      },
      "[" + CLI::detail::to_string(lo) + " - " + CLI::detail::to_string(hi) + "]");
}

// Any finite number (commands without a fixed band).
const CLI::Validator kFinite = range(-1e9, 1e9);

// A validator that runs the reader the run itself uses (`read` throws on bad text) and reports
// its message without the leading "<option>: " (CLI11 puts the option's name in front).
template <typename Read>
CLI::Validator reader_check(Read read, const std::string& option, const std::string& description) {
  return CLI::Validator(
      [read, option](std::string& text) -> std::string {
        try {
          read(text);
        } catch (const std::exception& e) {
          const std::string what = e.what(), prefix = option + ": ";
          return what.compare(0, prefix.size(), prefix) == 0 ? what.substr(prefix.size()) : what;
        }
        return {};
      },
      description);
}

// --hidden: comma-separated layer sizes, as parse_hidden reads them.
const CLI::Validator kHiddenList =
    reader_check([](const std::string& t) { quadfx::train::parse_hidden(t); }, "--hidden", "SIZES");

// --reward-weight NAME=W, as apply_reward_weight reads it.
const CLI::Validator kRewardWeight = reader_check(
    [](const std::string& t) {
      quadfx::train::RewardConfig c;
      quadfx::train::apply_reward_weight(t, c);
    },
    "--reward-weight", "NAME=W");

// The learner's tensors come and go every minibatch, many above glibc's mmap threshold (128 KiB
// to start with): each such allocation was a fresh mmap whose pages faulted in again and a
// munmap on free, and the faults serialise the threads on the address space. Kept in the heap
// instead (and the heap not trimmed back), a first-stage PPO update took 0.25 s instead of
// 0.57 (host_sim/train/README.md, "Throughput on two cores"). Allocations and results are unchanged.
void keep_freed_memory_in_the_heap() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);   // glibc's largest
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
}

}  // namespace

int main(int argc, char** argv) {
  using namespace quadfx::train;
  keep_freed_memory_in_the_heap();
  CLI::App app{"quadfx-train: PPO locomotion policy and LSTM friction estimator for quadfx"};
  app.require_subcommand(1);

  PolicyOptions po;
  auto* pol = app.add_subcommand("policy", "train the locomotion policy with PPO, then export + codegen");
  pol->add_option("--iterations", po.iterations, "train until this PPO iteration (counts across --resume, and on from an --init-from export's iterations)")
      ->check(range(1, 1000000))->capture_default_str();
  pol->add_option("--envs", po.envs, "parallel simulated robots")->check(range(1, 4096))->capture_default_str();
  // Table 4's values: the recipe's (compiled in, or --recipe FILE), unless given here.
  const quadfx::train::PpoConfig recipe = quadfx::train::recipe_ppo(quadfx::train::load_recipe(""), "recipe.json");
  auto from_recipe = [](const char* what, double v) {
    return std::string(what) + " (default: the recipe's, " + CLI::detail::to_string(v) + " in the compiled-in recipe.json)";
  };
  pol->add_option("--recipe", po.recipe,
                  "PPO hyper-parameters (Table 4) from this recipe file instead of the compiled-in host_sim/train/recipe.json")
      ->check(CLI::ExistingFile);
  pol->add_option("--steps", po.steps_per_env, from_recipe("policy steps per env per iteration", recipe.steps_per_env))
      ->check(range(2, 1000));
  pol->add_option("--out", po.out, "run folder: checkpoint.pt, progress.csv, reward_curves.png, export/")
      ->capture_default_str();
  pol->add_flag("--resume", po.resume, "continue from <out>/checkpoint.pt");
  pol->add_option("--contact", po.contact, "contact schedule of the gait terms: tanh or binary")
      ->check(CLI::IsMember({"tanh", "binary"}))->capture_default_str();
  pol->add_option("--seed", po.seed, "random seed")->capture_default_str();
  pol->add_option("--threads", po.threads, "simulation threads")->check(range(1, 64))->capture_default_str();
  pol->add_option("--torch-threads", po.torch_threads, "LibTorch threads")->check(range(1, 64))->capture_default_str();
  pol->add_flag("--mpi", po.mpi,
                "run as one rank of an MPI job (mpirun -np N / srun): --envs are the run's, split over the ranks; "
                "rank 0 writes checkpoints, logs and the export");
  pol->add_option("--shards", po.shards,
                  "in one process, sum over the envs as N MPI ranks would (the same policy as --mpi with N ranks, "
                  "bit for bit); 1: the single-process sums")
      ->check(range(1, 4096))->capture_default_str();
  pol->add_option("--learner-threads", po.learner_threads,
                  "threads of the PPO update: the local shards (--shards) on that many threads, each its own copy "
                  "of the network; the same policy as on one, bit for bit")
      ->check(range(1, 64))->capture_default_str();
  pol->add_option("--hidden", po.hidden, "actor/critic hidden layers, comma separated")->check(kHiddenList)->capture_default_str();
  pol->add_option("--init-std", po.init_std, from_recipe("initial action noise std (units of action)", recipe.init_std))
      ->check(range(0.01, 5.0));
  pol->add_option("--lr", po.learning_rate, from_recipe("initial learning rate (adaptive on KL)", recipe.learning_rate))
      ->check(range(1e-5, 1e-2));
  pol->add_option("--episode-s", po.episode_s, "episode length, s")->check(range(1.0, 60.0))->capture_default_str();
  pol->add_option("--tracking-scale", po.tracking_scale, "factor on Table 3's tracking weights (1 = as printed)")
      ->check(range(0.1, 100.0))->capture_default_str();
  pol->add_option("--stance-vel-sigma", po.stance_vel_sigma,
                  "(m/s)^2 of the stance-velocity penalty kernel 1 - exp(-|v_foot|^2 / sigma); smaller makes a foot "
                  "that is still in the air (or sliding) when the schedule says stance cost more")
      ->check(range(0.01, 100.0))->capture_default_str();
  pol->add_option("--stance-airborne-weight", po.stance_airborne_weight,
                  "penalty per policy step for a foot in the air while the schedule says stance, sum_f C_f "
                  "[no contact] (not in Table 3; 0: off)")
      ->check(range(0.0, 10.0))->capture_default_str();
  pol->add_option("--velocity-target", po.velocity_target,
                  "planar-velocity reward against the command as the controller shapes it (0.5 m/s^2 ramp) or as "
                  "commanded (the last one given counts)")
      ->check(CLI::IsMember({"shaped", "commanded"}))
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeLast)
      ->capture_default_str();
  pol->add_option("--fall-penalty", po.fall_penalty,
                  "reward -P on the policy step the robot falls, which ends the episode (not in Table 3; 0: off)")
      ->check(range(0.0, 1000.0))->capture_default_str();
  pol->add_option("--reward-weight", po.reward_weights,
                  "NAME=W: set a reward term's weight per policy step, signed (penalties negative), e.g. "
                  "com_height=-20; repeatable. Names as in progress.csv without rew_ (reward.hpp)")
      ->check(kRewardWeight)
      ->take_all();
  pol->add_option("--level", po.start_level, "curriculum level to start at (0..5; with --resume overrides the checkpoint's)")
      ->check(range(0, 5));
  pol->add_option("--trot-share", po.trot_share, "probability of trot at every level (default: the level's)")
      ->check(range(0.0, 1.0));
  pol->add_option("--com-cue", po.com_cue,
                  "probability that a command's CoM offset is the one for the env's friction (0: independent)")
      ->check(range(0.0, 1.0))->capture_default_str();
  pol->add_option("--com-min", po.com_min,
                  "lowest CoM height offset commanded at every level, m (default: the level's, -0.10 from level 3)")
      ->check(range(-0.15, 0.0));
  pol->add_option("--vx-min", po.vx_min,
                  "lowest forward speed commanded at every level, every gait, m/s (default: the level's, -1.0 from level 4)")
      ->check(range(-2.0, 0.0));
  pol->add_option("--other-gaits-vx-min", po.other_gait_vx_min, "pronk, pace, bound: lowest forward speed commanded, m/s (default -0.3)")
      ->check(range(-1.0, 3.0));
  pol->add_option("--other-gaits-vx-max", po.other_gait_vx_max, "pronk, pace, bound: highest forward speed commanded, m/s")
      ->check(range(0.0, 3.0));
  pol->add_option("--other-gaits-freq-min", po.other_gait_freq_min, "pronk, pace, bound: lowest gait frequency, Hz")
      ->check(range(1.5, 4.0));
  pol->add_option("--other-gaits-mu-min", po.other_gait_mu_min,
                  "pronk, pace, bound only on floors with at least this effective friction (else trot)")
      ->check(range(0.0, 1.25));
  pol->add_option("--straight-share", po.straight_share,
                  "share of commands with no lateral speed and no yaw rate (forward speed kept)")
      ->check(range(0.0, 1.0))->capture_default_str();
  pol->add_option("--heading-gain", po.heading_gain,
                  "heading hold in the loop, (rad/s) per rad: the yaw-rate command the policy sees and is "
                  "rewarded against comes from the heading error (0: the caller's yaw rate)")
      ->check(range(0.0, 5.0))->capture_default_str();
  pol->add_option("--position-along-max", po.position_along_max,
                  "the position hold's reach along the commanded path, m/s (default: the board's, " +
                      std::to_string(quadfx::fw::PolicyConfig{}.position_v_max_along_mps).substr(0, 4) +
                      "; up to the across-path limit, " +
                      std::to_string(quadfx::fw::PolicyConfig{}.position_v_max_mps).substr(0, 4) + ")")
      ->check(range(0.0, static_cast<double>(quadfx::fw::PolicyConfig{}.position_v_max_mps)));
  pol->add_option("--position-gain", po.position_gain,
                  "position hold in the loop, (m/s) per m: the velocity command the policy sees and is rewarded "
                  "against adds this times the command integrated against the leg odometry (0: off; the board's is "
                  + std::to_string(quadfx::fw::PolicyConfig{}.position_gain).substr(0, 4) + ")")
      ->check(range(0.0, 10.0))->capture_default_str();
  pol->add_option("--odometry-load-floor", po.odometry_load_floor_n,
                  "load floor of the leg odometry in the loop, N: a stance foot counts with its normal force above it, "
                  "from the joint torques (0: the contact schedule alone; default: the firmware's, " +
                      std::to_string(quadfx::fw::ReferenceGains{}.odometry_load_floor_n).substr(0, 4) + ")")
      ->check(range(0.0, 200.0));
  pol->add_flag("--odometry-load-loops", po.odometry_load_loops,
                "the load floor weighs the reference gait's loops and the estimator input too (default: only the "
                "odometry the position hold integrates; the loops keep the schedule odometry)");
  pol->add_option("--vel-sigma", po.vel_sigma, "(m/s)^2 of the planar-velocity tracking kernel exp(-|e|^2/sigma)")
      ->check(range(1e-3, 10.0))->capture_default_str();
  pol->add_option("--yaw-sigma", po.yaw_sigma, "(rad/s)^2 of the yaw-rate tracking kernel exp(-e^2/sigma)")
      ->check(range(1e-4, 1.0))->capture_default_str();
  pol->add_option("--mirror-weight", po.mirror_weight,
                  "coefficient of the left-right mirror loss on the actor (0: off)")
      ->check(range(0.0, 100.0))->capture_default_str();
  pol->add_option("--entropy-coef", po.entropy_coef,
                  from_recipe("PPO entropy bonus per action dimension (it raises the action noise while the policy "
                              "gradient is weak)", recipe.entropy_coef))
      ->check(range(0.0, 1.0));
  pol->add_option("--init-from", po.init_from,
                  "start a new run from an exported policy (e.g. weights/policy.safetensors): actor, "
                  "normaliser, std; fresh critic")
      ->check(CLI::ExistingFile);
  pol->add_option("--critic-warmup", po.critic_warmup, "iterations at the start of the run in which only the critic learns")
      ->check(range(0, 100000))->capture_default_str();
  pol->add_option("--anchor", po.anchor, "exported policy to hold the actor close to on --anchor-gaits samples")
      ->check(CLI::ExistingFile);
  pol->add_option("--anchor-gaits", po.anchor_gaits, "comma-separated gaits whose samples are anchored")
      ->capture_default_str();
  pol->add_option("--anchor-weight", po.anchor_weight,
                  "coefficient of the anchor term (KL to the anchor policy at its std; 0: off)")
      ->check(range(0.0, 1000.0))->capture_default_str();
  pol->add_option("--anchor-mu-min", po.anchor_mu_min,
                  "anchor only the samples on floors of at least this effective friction (the rest learn freely)")
      ->check(range(0.0, 1.25))->capture_default_str();
  pol->add_option("--low-mu-share", po.low_mu_share,
                  "share of the `multiply` floors drawn from the slippery end (level minimum .. 0.5; default 0.5)")
      ->check(range(0.0, 1.0));
  pol->add_flag("--hold-level", po.hold_level, "keep the curriculum at the start level (no promotion or demotion)");
  pol->add_option("--checkpoint-every", po.checkpoint_every, "iterations between checkpoints")
      ->check(range(1, 100000))->capture_default_str();
  pol->add_flag("!--no-export", po.do_export, "skip the export after training");
  pol->add_option("--export-dir", po.export_dir, "where the safetensors/spec/calibration go (default <out>/export)");
  pol->add_option("--codegen-out", po.codegen_out, "run quadfx-codegen into this folder (e.g. weights/generated)");
  pol->add_option("--codegen", po.codegen_exe, "path of quadfx-codegen (default: beside quadfx-train)");
  pol->add_option("--calibration-samples", po.calibration_samples, "observations in the calibration set")
      ->check(range(16, 1000000))->capture_default_str();
  pol->add_option("--name", po.name, "model name (C++ identifier, file stem)")->capture_default_str();
  // One stage of the recipe (its "policy" options, then the stage's, --iterations its `until`,
  // --resume when its folder has a checkpoint); options given here replace the recipe's.
  StageRequest sr;
  pol->add_option("--stage", sr.name,
                  "run this stage of the recipe (--list-stages) in <run-dir>/<its run folder>, with its options and "
                  "iteration bound, resuming from the folder's checkpoint; other options given replace the stage's");
  pol->add_flag("--list-stages", sr.list, "print the recipe's stages (name, run folder, until iteration, its variable)");
  pol->add_option("--run-dir", sr.run_dir, "with --stage: the regeneration's folder ({run}; regenerate-weights.sh RUN_DIR)")
      ->capture_default_str();
  pol->add_option("--value", sr.values,
                  "with --stage: KEY=VALUE for a {KEY} of the recipe's options (weights, generated: default "
                  "<run-dir>/KEY; codegen: beside quadfx-train; fall and the recipe's \"values\"); repeatable")
      ->take_all();
  pol->add_flag("--dry-run", sr.dry_run, "with --stage: print the stage's quadfx-train command and stop");

  PolicyOptions xo;
  auto* exp = app.add_subcommand("export", "export a trained policy checkpoint (safetensors, spec, calibration) + codegen");
  exp->add_option("--out", xo.out, "run folder holding checkpoint.pt")->capture_default_str();
  exp->add_option("--export-dir", xo.export_dir, "output folder (default <out>/export)");
  exp->add_option("--codegen-out", xo.codegen_out, "run quadfx-codegen into this folder");
  exp->add_option("--codegen", xo.codegen_exe, "path of quadfx-codegen");
  exp->add_option("--calibration-samples", xo.calibration_samples, "observations in the calibration set")
      ->check(range(16, 1000000))->capture_default_str();
  exp->add_option("--name", xo.name, "model name")->capture_default_str();
  exp->add_option("--seed", xo.seed, "seed of the calibration rollouts")->capture_default_str();

  EstimatorOptions eo;
  auto* est = app.add_subcommand("estimator", "train the LSTM friction estimator on rollouts of the policy, then export + codegen");
  est->add_option("--policy", eo.policy_checkpoint, "policy checkpoint (checkpoint.pt) or export (policy.safetensors)")
      ->capture_default_str();
  est->add_option("--out", eo.out, "run folder: checkpoint.pt, progress.csv, train_config.json, export/")
      ->capture_default_str();
  est->add_flag("--resume", eo.resume,
                "continue from <out>/checkpoint.pt (same options; the rollouts are collected again, --epochs may grow)");
  est->add_option("--checkpoint-every", eo.checkpoint_every, "epochs between checkpoints")
      ->check(range(1, 100000))->capture_default_str();
  est->add_flag("--mpi", eo.mpi,
                "run as one rank of an MPI job (mpirun -np N / srun): --envs are the run's, split over the ranks; "
                "rank 0 writes checkpoints, logs and the export");
  est->add_option("--shards", eo.shards,
                  "in one process, sum over the envs as N MPI ranks would (the same estimator as --mpi with N ranks, "
                  "bit for bit); 1: the single-process sums")
      ->check(range(1, 4096))->capture_default_str();
  est->add_option("--envs", eo.envs, "parallel robots per rollout round")->check(range(1, 4096))->capture_default_str();
  est->add_option("--rounds", eo.rollouts, "rollout rounds for training (one more is kept for validation)")
      ->check(range(1, 100))->capture_default_str();
  est->add_option("--seconds", eo.rollout_seconds, "length of each rollout, s")->check(range(4, 120))->capture_default_str();
  est->add_option("--hidden", eo.hidden, "LSTM hidden size (<= 64)")->check(range(1, 64))->capture_default_str();
  est->add_option("--epochs", eo.epochs, "training epochs")->check(range(1, 10000))->capture_default_str();
  est->add_option("--lr", eo.lr, "Adam learning rate (cosine-decayed to a tenth over the epochs)")
      ->check(range(1e-6, 1.0))->capture_default_str();
  est->add_option("--low-mu-weight", eo.low_mu_weight,
                  "extra loss weight of slippery samples: 1 + W at mu 0, falling to 1 at mu 0.5")
      ->check(range(0.0, 100.0))->capture_default_str();
  est->add_option("--low-mu-share", eo.low_mu_share, "share of the multiply rollout floors drawn from mu 0.05 .. 0.5")
      ->check(range(0.0, 1.0))->capture_default_str();
  est->add_option("--switch-every", eo.switch_every_s, "mean time between floor switches in a rollout, s (exponential)")
      ->check(range(0.5, 1000.0))->capture_default_str();
  est->add_option("--smooth-weight", eo.smooth_weight,
                  "loss weight of the squared change of the estimate between policy steps")
      ->check(range(0.0, 1000.0))->capture_default_str();
  est->add_option("--seq-len", eo.seq_len, "truncated-BPTT window, policy steps")->check(range(5, 5000))->capture_default_str();
  est->add_option("--threads", eo.threads, "simulation threads")->check(range(1, 64))->capture_default_str();
  est->add_option("--torch-threads", eo.torch_threads, "LibTorch threads")->check(range(1, 64))->capture_default_str();
  est->add_option("--seed", eo.seed, "random seed")->capture_default_str();
  est->add_option("--export-dir", eo.export_dir, "output folder (default <out>/export)");
  est->add_option("--codegen-out", eo.codegen_out, "run quadfx-codegen into this folder");
  est->add_option("--codegen", eo.codegen_exe, "path of quadfx-codegen");
  est->add_option("--name", eo.name, "model name")->capture_default_str();
  est->add_option("--latency-max", eo.latency_max_steps,
                  "rollout envs: actuation latency drawn uniform in 0 .. N physics steps per env (as quadfx-sim --latency)")
      ->check(range(0, 16))->capture_default_str();
  est->add_option("--noise-prob", eo.noise_prob,
                  "share of rollout envs whose sensors carry noise (gyro 0.05 rad/s, gravity 0.02, joints 0.005 rad, "
                  "0.3 rad/s std)")
      ->check(range(0.0, 1.0))->capture_default_str();
  est->add_option("--level", eo.level, "command curriculum level of the rollouts (at most the policy's)")
      ->check(range(0, 5))->capture_default_str();

  int pr_envs = 64, pr_steps = 500, pr_level = 0, pr_threads = 2;
  float pr_std = 0.0f;
  unsigned pr_seed = 1;
  float pr_vx = -100.0f, pr_mu = 0.0f;
  auto* prb = app.add_subcommand("probe", "run the env with Gaussian actions and print mean reward terms");
  prb->add_option("--envs", pr_envs)->check(range(1, 4096))->capture_default_str();
  prb->add_option("--steps", pr_steps, "policy steps")->check(range(1, 100000))->capture_default_str();
  prb->add_option("--std", pr_std, "action noise std (0: zero residual = reference gait)")->check(kFinite)->capture_default_str();
  prb->add_option("--level", pr_level, "curriculum level")->check(range(0, 5))->capture_default_str();
  prb->add_option("--threads", pr_threads)->check(range(1, 64))->capture_default_str();
  prb->add_option("--seed", pr_seed)->capture_default_str();
  prb->add_option("--vx", pr_vx, "fixed command: trot 2 Hz at this vx (default: sampled)")->check(kFinite);
  prb->add_option("--mu", pr_mu, "fixed floor, multiply mode (default: sampled)")->check(kFinite);

  EvalOptions vo;
  auto* ev = app.add_subcommand("eval", "run a trained policy (float, deterministic) under fixed commands; print speed and falls");
  ev->add_option("--policy", vo.policy_checkpoint, "policy checkpoint (checkpoint.pt) or export (policy.safetensors)")
      ->capture_default_str();
  ev->add_option("--envs", vo.envs, "robots (seeds)")->check(range(1, 1024))->capture_default_str();
  ev->add_option("--seconds", vo.seconds, "duration, s")->check(range(2.5, 600.0))->capture_default_str();
  ev->add_option("--vx", vo.vx, "m/s")->check(kFinite)->capture_default_str();
  ev->add_option("--vy", vo.vy, "m/s")->check(kFinite)->capture_default_str();
  ev->add_option("--wz", vo.wz, "rad/s")->check(kFinite)->capture_default_str();
  ev->add_option("--freq", vo.freq, "gait frequency, Hz")->check(range(1.5, 4.0))->capture_default_str();
  ev->add_option("--com", vo.com, "CoM height offset, m")->check(range(-0.15, 0.05))->capture_default_str();
  ev->add_option("--swing", vo.swing, "swing height, m")->check(range(0.02, 0.2))->capture_default_str();
  ev->add_option("--gait", vo.gait, "pronk, trot, pace, bound")->capture_default_str();
  ev->add_option("--mu", vo.mu, "ground coefficient")->check(CLI::PositiveNumber)->capture_default_str();
  ev->add_option("--combine", vo.combine, "average or multiply")->capture_default_str();
  ev->add_option("--threads", vo.threads)->check(range(1, 64))->capture_default_str();
  ev->add_option("--seed", vo.seed)->capture_default_str();
  ev->add_option("--heading-gain", vo.heading_gain,
                 "the controller's heading hold, (rad/s) per rad (0: off; default: the firmware's, " +
                     std::to_string(quadfx::fw::PolicyConfig{}.heading_gain).substr(0, 4) + ")")
      ->check(range(0.0, 5.0));
  ev->add_option("--motor-strength-min", vo.motor_strength_min, "motor strength drawn per joint from [min, max]")
      ->check(range(0.5, 1.5))->capture_default_str();
  ev->add_option("--motor-strength-max", vo.motor_strength_max)->check(range(0.5, 1.5))->capture_default_str();

  auto* rcp = app.add_subcommand("recipe", "print the compiled-in recipe (host_sim/train/recipe.json: Table 4 and the stages)");

  // Exit status: 0 done (or --help), 2 a bad command line, 1 the run failed.
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  if (rcp->parsed()) {
    std::fputs(kRecipeText, stdout);
    return 0;
  }
  if (ev->parsed()) return run_eval(vo);
  if (prb->parsed()) return probe(pr_envs, pr_steps, pr_std, pr_level, pr_threads, pr_seed, pr_vx, pr_mu);
  if (pol->parsed() && (sr.list || !sr.name.empty())) {
    // The stage's options go in front of the ones given, which replace them (a single-valued
    // option keeps its last occurrence only), then the command line is parsed again.
    std::vector<std::string> stage_argv;
    nlohmann::json recipe_json;
    try {
      recipe_json = load_recipe(po.recipe);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "quadfx-train policy: %s\n", e.what());
      return 2;
    }
    const int rc = expand_stage(sr, recipe_json, po.recipe.empty() ? "recipe.json (compiled in)" : po.recipe,
                                po.out != PolicyOptions{}.out, codegen_exe(po.codegen_exe), argc, argv, stage_argv);
    if (rc >= 0) return rc;
    stage_argv = last_occurrences(stage_argv, [&](const std::string& name) {
      const CLI::Option* opt = pol->get_option_no_throw(name);
      return opt != nullptr && opt->get_multi_option_policy() == CLI::MultiOptionPolicy::Throw;
    });
    if (sr.dry_run) {  // the command, without the request itself
      std::printf("%s\n", stage_command_line(stage_argv).c_str());
      return 0;
    }
    std::vector<char*> args;
    for (std::string& a : stage_argv) args.push_back(a.data());
    po = PolicyOptions{};
    try {
      app.parse(static_cast<int>(args.size()), args.data());
    } catch (const CLI::ParseError& e) {
      const int rc2 = app.exit(e);
      return rc2 == 0 ? 0 : 2;
    }
  }
  if (pol->parsed()) return run_policy(po);
  if (exp->parsed()) return export_policy_only(xo);
  if (est->parsed()) {
    if (eo.seq_len > eo.rollout_seconds * 50) {
      std::fprintf(stderr, "quadfx-train estimator: --seq-len %d longer than a rollout (%d steps)\n", eo.seq_len,
                   eo.rollout_seconds * 50);
      return 2;
    }
    return run_estimator(eo);
  }
  return 1;
}
