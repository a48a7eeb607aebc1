// The trainer's robot: one Bullet World and the board's control loop around the
// PolicyController whose network call the learner answers. Private to the environment's
// translation units (locomotion_env.cpp steps it, locomotion_env_state.cpp logs and saves it).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <optional>
#include <random>
#include <stdexcept>

#include "quadfx/app/control_loop.hpp"
#include "quadfx/fw/policy_controller.hpp"
#include "quadfx/train/locomotion_env.hpp"

namespace quadfx::train {
namespace locomotion_detail {

/// The generated network's place in the board's PolicyController, answered by the learner:
/// forward() keeps the observation the controller built and returns the learner's action.
class LearnerSeam final : public fw::FloatNetwork {
 public:
  void reset_state() noexcept override {}
  void forward(const float* obs, float* out) noexcept override {
    std::copy(obs, obs + fw::kPolicyObsSize, obs_);
    std::copy(action_, action_ + fw::kActionSize, out);
    ++calls_;
  }
  void set_action(const float* a) noexcept { std::copy(a, a + fw::kActionSize, action_); }
  const float* observation() const noexcept { return obs_; }
  std::uint64_t calls() const noexcept { return calls_; }

 private:
  float obs_[fw::kPolicyObsSize]{};
  float action_[fw::kActionSize]{};
  std::uint64_t calls_ = 0;
};

/// The model type of the trainer's PolicyController: its network is the seam (the controller
/// runs in InferenceMode::FloatReference); the fixed-point path is never taken.
struct LearnerModel {
  static constexpr int kInputSize = fw::kPolicyObsSize;
  static constexpr int kOutputSize = fw::kActionSize;
  static void forward_float(const float*, float* out) noexcept { std::fill(out, out + kOutputSize, 0.0f); }
};
using LearnerController = fw::PolicyController<LearnerModel>;

}  // namespace locomotion_detail

// One robot: the World, and the board's control loop (supervisor + PolicyController with the
// learner at its network call) fed in process, as quadfx-sim feeds it.
struct LocomotionEnv::Instance {
  Instance(const sim::WorldConfig& wc, const fw::PolicyConfig& pc, std::uint64_t seed)
      : world(wc), ctrl(fw::kGo1, pc), saved_ctrl(fw::kGo1, pc), rng(seed) {
    ctrl.set_float_reference(&seam);
    if (ctrl.reset(fw::InferenceMode::FloatReference) != fw::InferenceMode::FloatReference) {
      throw std::logic_error("LocomotionEnv: the controller did not take the learner's network");
    }
    loop.emplace(ctrl, fw::kGo1, nullptr, nullptr, app::LoopConfig{});
  }
  Instance(const Instance&) = delete;
  Instance& operator=(const Instance&) = delete;
  sim::World world;
  locomotion_detail::LearnerSeam seam;
  locomotion_detail::LearnerController ctrl, saved_ctrl;  // saved_*: the state before a look-ahead period
  std::optional<app::ControlLoop> loop, saved_loop;
  std::uint32_t tick = 0;  // control periods since the loop's reset
  std::mt19937_64 rng;
  fw::Commands cmd{};
  fw::JointVec a_prev1{}, a_prev2{};
  std::array<bool, fw::kNumLegs> contact_prev{};
  std::array<int, fw::kNumLegs> air_steps{};
  int step = 0;            // policy steps into the episode
  int max_steps = 750;
  int next_resample = 250;
  float added_mass_kg = 0.0f;
  bool fixed_cmd = false;    // commands fixed by set_fixed_commands
  bool fixed_floor = false;  // floor fixed by set_floor
  sim::CombineMode floor_mode = sim::CombineMode::Multiply;
  float floor_mu = 1.0f;     // ground material coefficient
  fw::JointVec qd_prev{};    // joint velocities at the previous policy step
  float obs[fw::kPolicyObsSize]{};
  float est_in[fw::kEstimatorInputSize]{};
  std::optional<sim::MetricsAccumulator> metrics;  // enable_metrics(): the first episode's
  bool metrics_open = false;                       // until that episode ends
  // Log accumulators (weighted term sums, steps, episodes, falls, raw tracking kernel).
  std::array<double, kNumRewardTerms> term_sum{};
  double steps_logged = 0, episodes = 0, falls = 0, track_raw = 0, loop_ends = 0;
  double cur_steps = 0, cur_episodes = 0, cur_falls = 0, cur_track = 0;  // curriculum window
  // Thread time of the step's parts since the last take_log(), s: Bullet (apply + step), the
  // board's loop (run_period and the look-ahead), measurement + reward + bookkeeping, resets.
  double physics_s = 0, controller_s = 0, reward_s = 0, reset_s = 0;
};

}  // namespace quadfx::train
