// A batch of environments stepped together, as PPO sees it. No LibTorch here: environments
// (the Bullet locomotion env, the toy env of the tests) compile without it.
//
// Layout: every buffer is row-major [num_envs x dim]. An environment that terminates or times
// out inside step() is reset there, and the observation written for it is the first one of its
// new episode (rsl_rl / Isaac Gym semantics).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace quadfx::train {

/// Named scalar figures (mean reward terms, episode lengths, curriculum level) for the log.
using LogItems = std::vector<std::pair<std::string, double>>;

class VecEnv {
 public:
  virtual ~VecEnv() = default;
  virtual int num_envs() const = 0;
  virtual int obs_dim() const = 0;
  /// Critic (privileged) observation width; the critic sees the actor's observation followed
  /// by privileged extras. Equal to obs_dim() when the env has none.
  virtual int critic_obs_dim() const { return obs_dim(); }
  virtual int act_dim() const = 0;
  /// Reset every environment; writes the first observation of each.
  virtual void reset_all(float* obs, float* critic_obs) = 0;
  /// Apply actions [N x act_dim]; write next obs, per-env reward, done (terminated or timed
  /// out) and time_out (episode ended by its length limit, for value bootstrapping).
  virtual void step(const float* actions, float* obs, float* critic_obs, float* rewards,
                    std::uint8_t* dones, std::uint8_t* time_outs) = 0;
  /// Weight of each env's current sample in the anchor term of PPO (OnPolicyRunner::set_anchor),
  /// e.g. 1 for the commands a fine-tuned policy must keep doing as before. Default: none.
  virtual void anchor_weights(float* w) const {
    for (int i = 0; i < num_envs(); ++i) w[i] = 0.0f;
  }
  /// Figures gathered since the last call (mean per-step reward terms etc.), then cleared.
  virtual LogItems take_log() { return {}; }
  /// Called once per PPO iteration before the rollout (curriculum updates).
  virtual void on_iteration(int /*iteration*/) {}
  /// Curriculum and RNG state for checkpoints, as an opaque string.
  virtual std::string save_state() const { return {}; }
  virtual void load_state(const std::string& /*state*/) {}
};

}  // namespace quadfx::train
