// LocomotionEnv's log, curriculum window, checkpoint state and per-env accessors (the
// stepping is in locomotion_env.cpp).
#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include "locomotion_instance.hpp"

namespace quadfx::train {

void LocomotionEnv::anchor_weights(float* w) const {
  for (int i = 0; i < config_.num_envs; ++i) {
    const Instance& e = *envs_[static_cast<size_t>(i)];
    const unsigned bit = 1u << static_cast<unsigned>(e.cmd.gait);
    const bool anchored = (config_.anchor_gaits & bit) != 0 &&
                          sim::combine_mu(e.floor_mode, e.floor_mu) >= config_.anchor_mu_min;
    w[i] = anchored ? 1.0f : 0.0f;
  }
}

void LocomotionEnv::set_shards(const ShardGroup* shards) {
  shards_ = shards;
  shard_layout(config_.num_envs, shards);  // throws when the envs do not split into the local shards
}

template <class F>
std::vector<double> LocomotionEnv::sum_over_run(size_t width, F&& f) {
  const int local = shards_ != nullptr ? shards_->local_shards() : 1;
  const size_t per_shard = envs_.size() / static_cast<size_t>(local);
  std::vector<std::vector<double>> part(static_cast<size_t>(local), std::vector<double>(width, 0.0));
  for (size_t i = 0; i < envs_.size(); ++i) f(*envs_[i], part[i / per_shard]);
  return shards_ != nullptr ? shards_->sum(part) : part[0];
}

LogItems LocomotionEnv::take_log() {
  // [0, kNumRewardTerms): term sums; then steps, episodes, falls, track, loop ends, and the
  // physics, controller, reward, reset thread seconds.
  constexpr size_t kT = kNumRewardTerms;
  const std::vector<double> run = sum_over_run(kT + 9, [](Instance& e, std::vector<double>& s) {
    s[kT + 5] += e.physics_s;
    s[kT + 6] += e.controller_s;
    s[kT + 7] += e.reward_s;
    s[kT + 8] += e.reset_s;
    e.physics_s = e.controller_s = e.reward_s = e.reset_s = 0;
    for (size_t k = 0; k < kT; ++k) s[k] += e.term_sum[k];
    s[kT] += e.steps_logged;
    s[kT + 1] += e.episodes;
    s[kT + 2] += e.falls;
    s[kT + 3] += e.track_raw;
    s[kT + 4] += e.loop_ends;
    e.term_sum.fill(0.0);
    e.steps_logged = e.episodes = e.falls = e.track_raw = e.loop_ends = 0;
  });
  const double* sum = run.data();
  const double steps = run[kT], episodes = run[kT + 1], falls = run[kT + 2], track = run[kT + 3],
               loop_ends = run[kT + 4], physics = run[kT + 5], controller = run[kT + 6], reward_time = run[kT + 7],
               reset = run[kT + 8];
  LogItems out;
  if (steps <= 0) return out;
  std::array<double, 4> group{};
  double total = 0;
  for (int k = 0; k < kNumRewardTerms; ++k) {
    const double m = sum[k] / steps;
    out.emplace_back(std::string("rew_") + kRewardTerms[k].name, m);
    group[static_cast<size_t>(kRewardTerms[k].group)] += m;
    total += m;
  }
  out.emplace_back("rew_total", total);
  for (int g = 0; g < 4; ++g) {
    out.emplace_back(std::string("grp_") + reward_group_name(static_cast<RewardGroup>(g)), group[g]);
  }
  out.emplace_back("tracking_kernel", track / steps);
  out.emplace_back("fall_rate", episodes > 0 ? falls / episodes : 0.0);
  out.emplace_back("survival_steps", steps / std::max(1.0, falls));  // policy steps per fall
  out.emplace_back("level", level_);
  out.emplace_back("loop_ends", loop_ends);  // episodes the supervisor ended (not a fall)
  // Thread seconds of the environment steps since the last call, summed over the envs (on T
  // threads the wall share is about this / T).
  out.emplace_back("cpu_physics_s", physics);
  out.emplace_back("cpu_controller_s", controller);
  out.emplace_back("cpu_reward_s", reward_time);
  out.emplace_back("cpu_reset_s", reset);
  return out;
}

void LocomotionEnv::on_iteration(int iteration) {
  last_iteration_ = iteration;
  if (!config_.curriculum) return;
  const std::vector<double> run = sum_over_run(4, [](Instance& e, std::vector<double>& s) {
    s[0] += e.cur_steps;
    s[1] += e.cur_episodes;
    s[2] += e.cur_falls;
    s[3] += e.cur_track;
  });
  const double steps = run[0], episodes = run[1], falls = run[2], track = run[3];
  ++iterations_at_level_;
  // Decide over windows of at least min_iterations_per_level iterations.
  if (iterations_at_level_ < config_.min_iterations_per_level || steps <= 0) return;
  const double tracking = track / steps;
  (void)episodes;
  const double survival = steps / std::max(1.0, falls);
  if (tracking > config_.promote_tracking && survival > config_.promote_survival_steps &&
      level_ + 1 < static_cast<int>(command_curriculum().size())) {
    ++level_;
  } else if (level_ > 0 && survival < config_.demote_survival_steps) {
    --level_;  // too hard: back to where the policy can still learn
  }
  // Next window (at the same or the new level).
  iterations_at_level_ = 0;
  for (auto& p : envs_) p->cur_steps = p->cur_episodes = p->cur_falls = p->cur_track = 0;
}

std::string LocomotionEnv::save_state() const {
  std::ostringstream os;
  os << "level " << level_ << " iterations_at_level " << iterations_at_level_ << " seed "
     << config_.seed << " iteration " << last_iteration_;
  return os.str();
}

void LocomotionEnv::load_state(const std::string& state) {
  std::istringstream is(state);
  std::string key;
  int level = level_, at_level = 0, iteration = 0;
  std::uint64_t seed = config_.seed;
  while (is >> key) {
    if (key == "level") is >> level;
    else if (key == "iterations_at_level") is >> at_level;
    else if (key == "seed") is >> seed;
    else if (key == "iteration") is >> iteration;
  }
  set_level(level);
  iterations_at_level_ = at_level;
  // Fresh, reproducible streams after a resume: derived from the seed and the iteration.
  for (size_t i = 0; i < envs_.size(); ++i) {
    envs_[i]->rng.seed(seed * 7919ULL + static_cast<std::uint64_t>(iteration) * 104729ULL +
                       static_cast<std::uint64_t>(config_.first_env) + i);
  }
}

const float* LocomotionEnv::estimator_input(int i) const { return envs_[static_cast<size_t>(i)]->est_in; }

float LocomotionEnv::effective_mu(int i) const {
  return envs_[static_cast<size_t>(i)]->world.truth().effective_mu_under_base;
}

void LocomotionEnv::set_floor(int i, sim::CombineMode mode, float mu_ground) {
  Instance& e = *envs_[static_cast<size_t>(i)];
  e.fixed_floor = true;
  e.floor_mode = mode;
  e.floor_mu = mu_ground;
  e.world.set_combine(mode);
  e.world.set_mu(mu_ground);
}

void LocomotionEnv::set_fixed_commands(int i, const fw::Commands& c) {
  Instance& e = *envs_[static_cast<size_t>(i)];
  e.fixed_cmd = true;
  e.cmd = c;
}

const sim::GroundTruth& LocomotionEnv::truth(int i) const {
  return envs_[static_cast<size_t>(i)]->world.truth();
}

const fw::Commands& LocomotionEnv::commands(int i) const { return envs_[static_cast<size_t>(i)]->cmd; }

void LocomotionEnv::enable_metrics(const sim::MetricsConfig& config) {
  for (auto& e : envs_) e->metrics.emplace(config);
}

const app::ControlLoop& LocomotionEnv::control_loop(int i) const { return *envs_[static_cast<size_t>(i)]->loop; }

sim::Summary LocomotionEnv::metrics_summary(int i) const {
  const Instance& e = *envs_[static_cast<size_t>(i)];
  if (!e.metrics) throw std::logic_error("LocomotionEnv::metrics_summary: enable_metrics() was not called");
  return e.metrics->summary();
}

}  // namespace quadfx::train
