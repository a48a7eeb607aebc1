// A point mass on a plane that must reach a target: small enough for PPO to learn in seconds,
// hard enough that a broken PPO (wrong sign, wrong GAE, no normalisation) does not.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include "quadfx/train/vec_env.hpp"

namespace quadfx::train::test {

class PointMassEnv final : public VecEnv {
 public:
  static constexpr int kObs = 6;   // position (2), velocity (2), target (2)
  static constexpr int kAct = 2;   // acceleration command, clipped to +-1
  static constexpr int kHorizon = 60;
  static constexpr float kDt = 0.1f;

  explicit PointMassEnv(int n, unsigned seed = 1) : n_(n), rng_(seed), s_(n) {}
  int num_envs() const override { return n_; }
  int obs_dim() const override { return kObs; }
  int act_dim() const override { return kAct; }

  void reset_all(float* obs, float* critic_obs) override {
    for (int i = 0; i < n_; ++i) reset(i);
    write(obs, critic_obs);
  }

  void step(const float* a, float* obs, float* critic_obs, float* rew, std::uint8_t* done,
            std::uint8_t* time_out) override {
    for (int i = 0; i < n_; ++i) {
      State& s = s_[i];
      float dist2 = 0.0f;
      for (int k = 0; k < 2; ++k) {
        const float u = std::clamp(a[i * kAct + k], -1.0f, 1.0f);
        s.v[k] += u * kDt * 2.0f;
        s.v[k] *= 0.95f;
        s.p[k] += s.v[k] * kDt;
        dist2 += (s.p[k] - s.g[k]) * (s.p[k] - s.g[k]);
      }
      rew[i] = std::exp(-dist2 / 0.05f) - 0.1f * dist2;
      s.t += 1;
      done[i] = 0;
      time_out[i] = 0;
      if (s.t >= kHorizon) {
        done[i] = 1;
        time_out[i] = 1;
        reset(i);
      }
    }
    write(obs, critic_obs);
  }

  /// Distance to the target of every env, mean.
  double mean_distance() const {
    double d = 0.0;
    for (const State& s : s_) d += std::hypot(s.p[0] - s.g[0], s.p[1] - s.g[1]);
    return d / n_;
  }
  int time(int i) const { return s_[i].t; }

  std::string save_state() const override {
    std::ostringstream os;
    os << rng_;
    return os.str();
  }
  void load_state(const std::string& st) override {
    std::istringstream is(st);
    is >> rng_;
  }

 private:
  struct State {
    float p[2]{}, v[2]{}, g[2]{};
    int t = 0;
  };
  void reset(int i) {
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    State& s = s_[i];
    s = State{};
    for (int k = 0; k < 2; ++k) {
      s.p[k] = u(rng_);
      s.g[k] = u(rng_);
    }
  }
  void write(float* obs, float* critic_obs) const {
    for (int i = 0; i < n_; ++i) {
      const State& s = s_[i];
      const float o[kObs] = {s.p[0], s.p[1], s.v[0], s.v[1], s.g[0], s.g[1]};
      std::copy(o, o + kObs, obs + i * kObs);
      std::copy(o, o + kObs, critic_obs + i * kObs);
    }
  }
  int n_;
  std::mt19937 rng_;
  std::vector<State> s_;
};

}  // namespace quadfx::train::test
