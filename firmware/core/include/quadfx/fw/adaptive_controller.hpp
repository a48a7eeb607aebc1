// AdaptiveController: the paper's two layers on the board.
//
// Decision layer, every policy step (50 Hz), before the policy:
//   in      = PolicyCore::estimator_input(sensors, commands)  (64 floats, proprioception only)
//   mu_raw  = Estimator(in)            (generated LSTM + head, state persists across steps)
//   mu_c    = clamp(mu_raw, 0, 2)
//   mu_est  = mu_est + a * (mu_c - mu_est),  a = dt / (tau + dt)   (first-order low-pass,
//             tau = AdaptiveConfig::estimate_filter_tau_s; the first step after reset takes mu_c)
//   h_table = Table::lookup(mu_est, |v_cmd|)     (generated decision table, |v| = planar speed)
//   h_com   = h_com + clamp(h_table - h_com, +-kMaxOffsetRate * dt)   (rate limit, no jumps)
//   during the first kWarmupSteps policy steps the LSTM runs but h_com stays at 0: the
//   estimate needs proprioceptive history before it means anything.
// Execution layer: PolicyController's loop with commands.com_height_offset_m = h_com (the
// decimation: decimating_controller.hpp).
//
// The low-pass: the LSTM's output ripples with the gait (single-step spikes of +-0.05 - 0.1 on a
// steady floor) and one spike is enough to leave the target's 0.1 band after a floor switch;
// 0.1 s (5 policy steps) removes them for ~0.1 s of lag (measured: host_sim/train/README.md).
//
// Estimator: generated LSTM model type (Model::State, kInputSize 64, kOutputSize 1).
// Table: a type with `static float lookup(float mu, float speed_mps) noexcept`; for the
// shipped table (weights/generated/quadfx/weights/decision_table.hpp) use GeneratedDecisionTable
// (quadfx/fw/deployed_models.hpp, in quadfx::weights).
#pragma once

#include <cmath>

#include "quadfx/fw/decimating_controller.hpp"
#include "quadfx/fw/network.hpp"

namespace quadfx::fw {

struct AdaptiveConfig {
  float max_offset_rate_m_s = 0.2f;  // CoM height change per second at most
  int warmup_policy_steps = 100;     // 2 s at 50 Hz
  float mu_min = 0.0f;
  float mu_max = 2.0f;
  float estimate_filter_tau_s = 0.1f;  // low-pass time constant of the estimate (0: raw)
};

template <class Policy, class Estimator, class Table>
class AdaptiveController final
    : public DecimatingController<AdaptiveController<Policy, Estimator, Table>> {
  using Base = DecimatingController<AdaptiveController<Policy, Estimator, Table>>;
  friend Base;
  static_assert(Policy::kInputSize == kPolicyObsSize,
                "policy network input must be the 58-float observation (observation.hpp)");
  static_assert(Policy::kOutputSize == kActionSize, "policy network must output 12 actions");
  static_assert(Estimator::kInputSize == kEstimatorInputSize,
                "estimator input must be the 64-float estimator input (observation.hpp)");
  static_assert(Estimator::kOutputSize == 1, "estimator must output one friction estimate");

 public:
  explicit AdaptiveController(const RobotDescription& robot = kGo1,
                              const PolicyConfig& config = PolicyConfig{},
                              const AdaptiveConfig& adaptive = AdaptiveConfig{}) noexcept
      : Base(robot, config),
        cfg_(adaptive),
        estimate_alpha_(adaptive.estimate_filter_tau_s > 0.0f
                            ? Rates::kPolicyDt / (adaptive.estimate_filter_tau_s + Rates::kPolicyDt)
                            : 1.0f) {
    reset();
  }

  void set_float_reference(FloatNetwork* policy, FloatNetwork* estimator) noexcept {
    policy_.set_float_reference(policy);
    estimator_.set_float_reference(estimator);
  }
  bool float_reference_available() const noexcept {
    return policy_.float_reference_available() && estimator_.float_reference_available();
  }

  void reset() noexcept override { reset(requested_mode_); }
  /// Reset and select the inference mode for both networks; returns the mode in use.
  InferenceMode reset(InferenceMode mode) noexcept {
    requested_mode_ = mode;
    const InferenceMode m = float_reference_available() ? mode : InferenceMode::FixedPoint;
    policy_.reset(m);
    estimator_.reset(m);
    Base::restart();
    policy_steps_ = 0;
    mu_raw_ = 0.0f;
    mu_est_ = 0.0f;
    h_com_m_ = 0.0f;
    return m;
  }
  InferenceMode mode() const noexcept { return policy_.mode(); }

  /// The decision layer's friction estimate (low-passed; what the table and the telemetry see).
  float friction_estimate() const noexcept { return mu_est_; }
  /// The estimator network's last output, clamped to [mu_min, mu_max], before the low-pass.
  float friction_estimate_raw() const noexcept { return mu_raw_; }
  float com_height_offset_m() const noexcept { return h_com_m_; }
  const float* estimator_input() const noexcept { return est_in_; }
  const float* observation() const noexcept { return obs_; }

 private:
  // DecimatingController's hooks: the execution layer's commands carry h_com.
  Commands execution_commands(const Commands& commands) const noexcept {
    Commands c = commands;
    c.com_height_offset_m = h_com_m_;
    return c;
  }
  void network_step(const Sensors& sensors, const Commands& commands, Actuation& held) noexcept {
    // Decision layer.
    core_.estimator_input(sensors, commands, est_in_);
    float mu_raw[1] = {0.0f};
    estimator_.forward(est_in_, mu_raw);
    float mu = std::isfinite(mu_raw[0]) ? mu_raw[0] : mu_raw_;  // a NaN holds the last output
    mu = mu < cfg_.mu_min ? cfg_.mu_min : (mu > cfg_.mu_max ? cfg_.mu_max : mu);
    mu_raw_ = mu;
    if (policy_steps_ == 0 || estimate_alpha_ >= 1.0f) {
      mu_est_ = mu;
    } else {
      mu_est_ += estimate_alpha_ * (mu - mu_est_);
    }
    const float speed = std::sqrt(commands.vx_mps * commands.vx_mps +
                                  commands.vy_mps * commands.vy_mps);
    float target = policy_steps_ < static_cast<std::uint32_t>(cfg_.warmup_policy_steps)
                       ? 0.0f
                       : Table::lookup(mu_est_, std::isfinite(speed) ? speed : 0.0f);
    if (!std::isfinite(target)) target = h_com_m_;
    const float dmax = cfg_.max_offset_rate_m_s * Rates::kPolicyDt;
    float dh = target - h_com_m_;
    dh = dh < -dmax ? -dmax : (dh > dmax ? dmax : dh);
    h_com_m_ += dh;
    // Execution layer.
    core_.prepare(sensors, execution_commands(commands), obs_);
    policy_.forward(obs_, action_);
    core_.apply(action_, held);
    core_.set_friction_estimate(mu_est_);
    ++policy_steps_;
  }

  using Base::core_;
  AdaptiveConfig cfg_;
  float estimate_alpha_;  // dt / (tau + dt) of the estimate's low-pass; 1: no filter
  NetworkRunner<Policy> policy_{};
  NetworkRunner<Estimator> estimator_{};
  InferenceMode requested_mode_ = InferenceMode::FixedPoint;
  std::uint32_t policy_steps_ = 0;
  float mu_raw_ = 0.0f;
  float mu_est_ = 0.0f;
  float h_com_m_ = 0.0f;
  float est_in_[kEstimatorInputSize] = {};
  float obs_[kPolicyObsSize] = {};
  float action_[kActionSize] = {};
};

}  // namespace quadfx::fw
