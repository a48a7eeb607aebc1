// N Bullet worlds, each with the board's control loop, as one VecEnv for PPO.
//
// Each environment runs what the board runs: app::ControlLoop (sensor checks, watchdog,
// command clamps, actuation clamps) around fw::PolicyController, fed in process as quadfx-sim
// feeds it, with the learner at the one seam where the board calls the generated network
// (the controller's network call, answered by the action PPO chose). One policy step (50 Hz):
//   action = policy(obs)                                  (PPO, outside)
//   4 x { actuation = ControlLoop::run_period(sensors, commands, tick)
//                      (1st: observation -> network call = action -> residual; others: the
//                       held residual on the reference gait, PolicyController's decimation)
//         world.apply(actuation); world.step(); measure }  (200 Hz)
//   reward = sum_k w_k term_k(step record)               (reward_terms.hpp, reward.hpp)
//   termination, command resampling, reset if done
//   obs, est_in: the next policy period run as far as the network call and undone
//                (look_ahead: the observation the controller builds there, and the estimator
//                input the board's AdaptiveController would build before it)
// The observation builder, the residual, the decimation and the supervisor are never
// re-implemented here.
//
// Environments are stepped on `threads` std::threads, each owning a contiguous slice.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "quadfx/app/control_loop.hpp"
#include "quadfx/fw/contact.hpp"
#include "quadfx/fw/observation.hpp"
#include "quadfx/fw/types.hpp"
#include "quadfx/sim/metrics.hpp"
#include "quadfx/sim/world.hpp"
#include "quadfx/train/reward.hpp"
#include "quadfx/train/reward_terms.hpp"
#include "quadfx/train/shards.hpp"
#include "quadfx/train/vec_env.hpp"

namespace quadfx::train {

/// Privileged extras appended to the actor observation for the critic.
inline constexpr int kPrivilegedSize = 11;

/// Command ranges of one curriculum level.
struct CommandLevel {
  float vx_min, vx_max;     // m/s
  float vy_abs;             // |vy| <= vy_abs
  float wz_abs;             // |wz| <= wz_abs
  float freq_min, freq_max; // Hz
  float trot_prob;          // probability of trot; other gaits share the rest equally
  float mu_eff_min;         // lowest effective friction sampled at this level
  float com_offset_min_m;   // CoM height offset band of this level (within CommandRanges)
};

/// CoM offset of the training cue for an effective friction: -0.08 m at mu <= 0.1, -0.05 m at
/// 0.3, 0 from 0.6 up, linear in between.
float com_cue_offset(float mu_eff) noexcept;

/// The curriculum (trot at low speed first, then wider speed, then every gait).
const std::vector<CommandLevel>& command_curriculum();

/// Command-independent ranges (fitted to the Go1-class robot, README explains them).
struct CommandRanges {
  float com_offset_min_m = -0.10f, com_offset_max_m = 0.03f;
  // Lowest CoM offset commanded at every level, in place of the level's band (unset: the
  // level's, at most com_offset_min_m). The targets' -0.10 m is the edge of the default band.
  std::optional<float> com_min_m;
  float swing_min_m = 0.04f, swing_max_m = 0.12f;
  float mu_eff_max = 1.25f;
  float low_mu_prob = 0.5f, low_mu_max = 0.5f;  // `multiply` floors drawn from [mu_min, low_mu_max]
  // CoM-height cue: with this probability a command's CoM offset is the one the decision layer
  // would choose for the env's true friction (com_cue_offset) plus +-com_cue_noise_m, instead
  // of uniform over the band. The deployed system commands low CoM heights on slippery floors,
  // so training sees the same joint distribution of command and floor. 0 = independent (paper).
  float com_cue_prob = 0.0f;
  float com_cue_noise_m = 0.01f;
  float added_mass_min_kg = -0.5f, added_mass_max_kg = 1.5f;
  float motor_strength_min = 0.9f, motor_strength_max = 1.1f;
  // Sensors and actuation, drawn per env when the env is made: actuation latency uniform in
  // 0 .. latency_max_steps physics steps; with probability sensor_noise_prob the env's sensors
  // carry the noise of `noise` (std per channel, as quadfx-sim's --gyro-noise etc.), else none.
  int latency_max_steps = 0;
  float sensor_noise_prob = 0.0f;
  float gyro_noise_rad_s = 0.05f, gravity_noise = 0.02f, joint_pos_noise_rad = 0.005f, joint_vel_noise_rad_s = 0.3f;
  float zero_command_prob = 0.1f;
  // Straight-line commands: with this probability a command keeps its forward speed and has no
  // lateral speed and no yaw rate (zero yaw is where heading drift shows; uniform draws rarely
  // come near it). 0: no extra draw, the command stream of earlier runs is unchanged.
  float straight_prob = 0.0f;
  // Pronk, pace and bound: forward speed and lowest frequency capped at every level. The
  // reference gait of these falls at 1.0 m/s on its own, so commands far beyond the 1.5 m/s the
  // targets ask for only end episodes early (measured: 0.7 falls per 15 s episode at level 3
  // with the trot range), and the residual never sees the speeds it has to learn.
  float other_gait_vx_min = -0.3f, other_gait_vx_max = 1.8f;
  // Lowest forward speed commanded at every level, every gait (the other gaits stay at or above
  // other_gait_vx_min): a command band that ends at the -1.0 m/s the targets ask for leaves the
  // edge itself rarely drawn. Above 10: the level's own.
  float vx_min = 100.0f;
  float other_gait_freq_min = 2.0f;
  // Below this effective friction only trot is commanded (the targets of the other gaits are
  // on mu 1.0; the slippery floors are there for the decision layer, which trots). 0: any.
  float other_gait_mu_min = 0.0f;
};

struct LocomotionEnvConfig {
  int num_envs = 256;
  /// Index of this env set's first env in the run (an MPI rank's envs: rank x num_envs): env i
  /// is drawn (mass, latency, noise, seeds) as env first_env + i of a run from env 0.
  int first_env = 0;
  int threads = 2;
  std::uint64_t seed = 1;
  fw::ContactMode contact = fw::ContactMode::Tanh;
  float episode_s = 15.0f;
  float resample_s = 5.0f;
  RewardConfig reward = RewardConfig::quadfx();
  CommandRanges ranges{};
  int start_level = 0;
  bool curriculum = true;
  float trot_prob_override = -1.0f;  // >= 0: probability of trot at every level
  unsigned anchor_gaits = 0;         // bit 1 << int(gait): that gait's samples are anchored ...
  float anchor_mu_min = 0.0f;        // ... on floors of at least this effective friction
  int min_iterations_per_level = 30;
  float promote_tracking = 0.65f;      // mean planar-velocity kernel to move up a level
  float promote_survival_steps = 300;  // and mean policy steps between falls (6 s)
  float demote_survival_steps = 100;   // down a level below this (2 s between falls)
  bool stagger_episodes = true;  // reset_all() starts each env at a random point of its episode
  /// The controller's heading hold (PolicyConfig::heading_gain). With it on, the yaw-rate
  /// command the policy sees comes from the heading error each policy step, and the yaw-rate
  /// reward is against that command (legged_gym's heading command); 0: the caller's yaw rate,
  /// passed through and rewarded. The estimator's rollouts run the firmware's default.
  float heading_gain = 0.0f;
  /// The odometry's load floor in the loop (ReferenceGains::odometry_load_floor_n, N; unset:
  /// the firmware's default, what the board runs: 20 N on the position hold's odometry).
  std::optional<float> odometry_load_floor_n;
  /// The floor weighs the reference gait's loops and the estimator input too, not only the
  /// position hold's odometry (ReferenceGains::odometry_load_hold_only false; default: the
  /// firmware's, the hold's alone).
  bool odometry_load_loops = false;
  /// The position hold in the loop (PolicyConfig::position_gain, 1/s; < 0: the firmware's).
  /// The planar-velocity reward is against the command with its correction, what the policy sees.
  float position_gain = -1.0f;
  /// The hold's reach along the commanded path (PolicyConfig::position_v_max_along_mps, m/s;
  /// unset: the firmware's).
  std::optional<float> position_v_max_along_mps;
  /// The planar-velocity reward's target: true, the command as PolicyCore shaped it
  /// (PolicyConfig::command_accel_mps2), which the policy, the reference gait and the estimator
  /// see; false, the caller's command. Against the caller's, the 0.5 m/s^2 ramp after each
  /// resample (half of a 5 s command window for a typical change) paid for running ahead of the
  /// command the policy sees, mostly forwards: trot at 1.0 m/s ran 1.3 - 1.46.
  bool reward_shaped_velocity = true;
};

class LocomotionEnv final : public VecEnv {
 public:
  explicit LocomotionEnv(const LocomotionEnvConfig& config);
  ~LocomotionEnv() override;

  int num_envs() const override { return config_.num_envs; }
  int obs_dim() const override { return fw::kPolicyObsSize; }
  int critic_obs_dim() const override { return fw::kPolicyObsSize + kPrivilegedSize; }
  int act_dim() const override { return fw::kActionSize; }
  void reset_all(float* obs, float* critic_obs) override;
  void step(const float* actions, float* obs, float* critic_obs, float* rewards,
            std::uint8_t* dones, std::uint8_t* time_outs) override;
  LogItems take_log() override;
  void anchor_weights(float* w) const override;
  void on_iteration(int iteration) override;
  std::string save_state() const override;
  void load_state(const std::string& state) override;

  int level() const { return level_; }
  void set_level(int level);
  /// The shards the envs of the run are split into (shards.hpp): take_log's figures and the
  /// curriculum's windows are then sums over the whole run, formed per shard (this env's envs
  /// are the process's local shards). nullptr: this env alone.
  void set_shards(const ShardGroup* shards);
  const LocomotionEnvConfig& config() const { return config_; }

  /// Estimator input of env i, built by PolicyCore::estimator_input just before the last
  /// prepare() (the firmware's order), and the ground-truth effective friction under it.
  const float* estimator_input(int i) const;
  float effective_mu(int i) const;
  /// Change env i's floor now (switching-floor rollouts).
  void set_floor(int i, sim::CombineMode mode, float mu_ground);
  /// Per-env commands override (evaluation): applied now and kept on resets.
  void set_fixed_commands(int i, const fw::Commands& c);
  const sim::GroundTruth& truth(int i) const;
  const fw::Commands& commands(int i) const;
  /// Evaluation: from the next reset_all(), each env's first episode is measured with the
  /// simulator's metrics (metrics.hpp, every control period, as quadfx-sim run measures).
  void enable_metrics(const sim::MetricsConfig& config);
  sim::Summary metrics_summary(int i) const;
  /// The board's control loop env i runs (its supervisor's counters since the last reset).
  const app::ControlLoop& control_loop(int i) const;

  /// Parse "0.05..1.25"-style mu from an effective coefficient and mode.
  static float ground_mu_for_effective(sim::CombineMode mode, float mu_eff);

 private:
  struct Instance;
  void reset_instance(Instance& e);
  void sample_commands(Instance& e);
  void sample_floor(Instance& e);
  void step_instance(Instance& e, const float* action, float* obs, float* critic_obs,
                     float& reward, std::uint8_t& done, std::uint8_t& time_out);
  /// Runs the next control period as far as the network call and back (controller and loop
  /// restored): the observation the controller builds there is the learner's next input.
  /// False when that period would not run the policy (not a network step of the controller's
  /// decimation, DecimatingController::runs_network_next, or the supervisor holds it).
  bool look_ahead(Instance& e);
  /// One control period's measurements into the step record (and the metrics, if enabled).
  void measure_period(Instance& e, StepRecord& rec);
  void write_obs(Instance& e, float* obs, float* critic_obs);
  template <class F>
  void parallel_for(F&& f);

  LocomotionEnvConfig config_;
  std::vector<std::unique_ptr<Instance>> envs_;
  int level_ = 0;
  int iterations_at_level_ = 0;
  int last_iteration_ = 0;
  std::mt19937_64 rng_;
  const ShardGroup* shards_ = nullptr;
  /// Per-env figures summed over each local shard (f(instance, sums) adds env's), then over the
  /// run in shard order; one shard without a group: the plain sum.
  template <class F>
  std::vector<double> sum_over_run(size_t width, F&& f);
};

}  // namespace quadfx::train
