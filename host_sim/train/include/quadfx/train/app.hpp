// quadfx-train sub-commands (implemented in the LibTorch translation units policy.cpp, estimator.cpp, eval.cpp; this
// header stays free of LibTorch so the command line compiles quickly).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace quadfx::train {

struct PolicyOptions {
  int iterations = 1500;
  int envs = 256;
  // The PPO hyper-parameters (Table 4) come from the recipe (host_sim/train/recipe.json,
  // compiled in; `recipe` names another copy); an option given (>= 0 here) replaces its value.
  std::string recipe;
  int steps_per_env = -1;
  int threads = 2;          // simulation threads (per process)
  int torch_threads = 1;    // LibTorch intra-op threads (1 measured fastest: see README)
  bool mpi = false;         // one rank of an MPI job: the run's envs split over the ranks (shards.hpp)
  int shards = 1;           // without MPI: reduce as this many ranks would (same arithmetic as --mpi with N ranks)
  int learner_threads = 1;  // threads of the PPO update, whole shards each (PpoConfig::learner_threads)
  std::string out = "runs/policy";
  bool resume = false;
  std::string contact = "tanh";  // tanh | binary
  std::uint64_t seed = 1;
  int checkpoint_every = 50;
  int start_level = -1;     // -1: 0 for a new run, the checkpoint's on --resume
  std::string hidden = "256,128,64";
  float init_std = -1.0f;
  float learning_rate = -1.0f;
  float episode_s = 15.0f;
  float tracking_scale = 10.0f;  // multiplies Table 3's two tracking weights (README)
  float stance_vel_sigma = 10.0f;  // (m/s)^2 of the stance-velocity kernel (walk-these-ways: 10)
  float stance_airborne_weight = 0.0f;  // penalty per foot fully in the air at stance (not in Table 3)
  float fall_penalty = 0.0f;            // reward -P on the step the robot falls (not in Table 3)
  std::string velocity_target = "shaped";  // velocity reward against: shaped | commanded (LocomotionEnvConfig)
  std::vector<std::string> reward_weights;  // "NAME=W": per-step weight of a reward term (reward.hpp names)
  float trot_share = -1.0f;      // probability of trot at every level (< 0: the level's own)
  bool hold_level = false;       // no promotion or demotion: stay at the start level
  float com_cue = 0.0f;          // probability of the friction-matched CoM command (README)
  std::optional<float> com_min;  // lowest CoM offset commanded at every level (unset: the level's)
  float vx_min = 100.0f;              // > 10: the levels' own
  float other_gait_vx_min = -100.0f;  // < -10: CommandRanges' default
  float other_gait_vx_max = -1.0f;    // < 0: CommandRanges' defaults
  float other_gait_freq_min = -1.0f;
  float other_gait_mu_min = -1.0f;
  std::string init_from;         // exported policy (.safetensors) to start a new run from
  int critic_warmup = 0;         // iterations of critic-only learning after --init-from
  std::string anchor;            // exported policy the actor is held close to ...
  std::string anchor_gaits = "trot";  // ... on the samples of these gaits ...
  float anchor_weight = 0.0f;    // ... with this coefficient (0: no anchor) ...
  float anchor_mu_min = 0.0f;    // ... on floors of at least this effective friction
  float low_mu_share = -1.0f;    // share of `multiply` floors from the slippery end (< 0: default)
  float straight_share = 0.0f;   // share of commands with no lateral speed and no yaw rate
  float heading_gain = 0.0f;     // the controller's heading hold in the loop (PolicyConfig::heading_gain)
  float position_gain = 0.0f;    // the position hold in the loop (PolicyConfig::position_gain; 0: off)
  std::optional<float> position_along_max;  // its reach along the path (PolicyConfig::position_v_max_along_mps; unset: the firmware's)
  std::optional<float> odometry_load_floor_n;  // the odometry's load floor (ReferenceGains::odometry_load_floor_n; unset: the firmware's)
  bool odometry_load_loops = false;     // the floor weighs the loops too (ReferenceGains::odometry_load_hold_only false)
  float vel_sigma = 0.25f;       // (m/s)^2 of the planar-velocity tracking kernel (RewardConfig::sigma_vel)
  float yaw_sigma = 0.05f;       // (rad/s)^2 of the yaw-rate tracking kernel (RewardConfig::sigma_yaw)
  float mirror_weight = 0.0f;    // coefficient of the left-right mirror loss (PpoConfig::mirror_coef)
  float entropy_coef = -1.0f;    // PPO's entropy bonus (PpoConfig::entropy_coef)
  // Export after training (safetensors + spec + calibration + codegen).
  bool do_export = true;
  std::string export_dir;     // default <out>/export
  std::string codegen_out;    // quadfx-codegen --out-dir (empty: skip codegen)
  std::string codegen_exe;    // default: quadfx-codegen beside quadfx-train
  int calibration_samples = 2048;
  std::string name = "policy";
};

struct EstimatorOptions {
  std::string policy_checkpoint = "runs/policy/checkpoint.pt";
  std::string out = "runs/estimator";
  int envs = 64;
  int rollout_seconds = 20;
  int rollouts = 64;          // rounds of `envs` episodes each (more rounds were the lever: README;
                              // 64 x 60 epochs settled 199 of 200 held-out floor switches, 32 x 40: 179)
  int hidden = 64;            // LSTM hidden size (64 x 32 rounds: validation 0.128; 32 x 24: 0.147)
  int epochs = 60;
  double lr = 3e-3;           // Adam, cosine-decayed to lr / 10 over the epochs
  double low_mu_weight = 0.0; // extra loss weight of slippery samples (1 + w at mu 0, 1 from 0.5)
  float low_mu_share = 0.5f;  // share of the `multiply` rollout floors drawn from 0.05 .. 0.5
  float switch_every_s = 6.0f;  // mean time between floor switches in a rollout, s
  double smooth_weight = 0.5; // loss weight of (y_t - y_{t-1})^2 (2, then 1 for earlier policies; 0.5 for this one: README)
  int seq_len = 100;          // truncated BPTT window, policy steps (2 s)
  int threads = 2;
  int torch_threads = 1;
  std::uint64_t seed = 1;
  std::string export_dir;
  std::string codegen_out;
  std::string codegen_exe;
  std::string name = "estimator";
  std::string contact = "tanh";
  bool resume = false;         // continue <out>/checkpoint.pt (the rollouts are collected again)
  bool mpi = false;            // one rank of an MPI job: the run's envs split over the ranks (shards.hpp)
  int shards = 1;              // without MPI: reduce as this many ranks would
  int checkpoint_every = 5;    // epochs between checkpoints
  int level = 2;              // command level of the rollouts (at most the policy's; 2: trot only, 0..2 m/s)
  int latency_max_steps = 2;  // rollout envs: actuation latency uniform in 0 .. this many physics steps
  float noise_prob = 0.5f;    // share of rollout envs with sensor noise (levels: CommandRanges)
};

struct EvalOptions {
  std::string policy_checkpoint = "runs/policy/checkpoint.pt";
  int envs = 5;               // seeds
  float seconds = 20.0f;
  float vx = 1.0f, vy = 0.0f, wz = 0.0f, freq = 2.0f, com = 0.0f, swing = 0.08f;
  std::string gait = "trot";
  float mu = 1.0f;
  std::string combine = "multiply";
  int threads = 2;
  std::uint64_t seed = 1;
  float heading_gain = -1.0f;  // the controller's heading hold (< 0: PolicyConfig's default, the board's)
  float motor_strength_min = 1.0f, motor_strength_max = 1.0f;  // per joint per robot
};

/// Each returns the process exit code; errors are printed, naming what was wrong.
int run_policy(const PolicyOptions& o);
int export_policy_only(const PolicyOptions& o);
int run_estimator(const EstimatorOptions& o);
int run_eval(const EvalOptions& o);

}  // namespace quadfx::train
