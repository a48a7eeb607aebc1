// PolicyController: the execution layer alone (learned policy at a fixed CoM height).
//
// Every Rates::kDecimation-th control step (50 Hz at 200 Hz):
//   obs = PolicyCore::prepare(sensors, commands)       (gait clock, reference gait, 58 floats)
//   action = PolicyModel(obs)                          (generated network, fixed point or float)
//   PolicyCore::apply(action) -> Actuation             (residual on the reference, PD gains)
// and the Actuation is held in between. The CoM height offset is the one in Commands.
//
// PolicyModel is a generated model type (quadfx-codegen's quadfx/weights/<name>.hpp: Model with
// kInputSize 58, kOutputSize 12, forward_float); see network.hpp for the two inference modes. The
// controller is a header template so any generated model slots in as its argument (the shipped
// ones: quadfx/fw/deployed_models.hpp in quadfx::weights).
#pragma once

#include "quadfx/fw/network.hpp"
#include "quadfx/fw/policy_core.hpp"

namespace quadfx::fw {

template <class PolicyModel>
class PolicyController final : public Controller {
  static_assert(PolicyModel::kInputSize == kPolicyObsSize,
                "policy network input must be the 58-float observation (observation.hpp)");
  static_assert(PolicyModel::kOutputSize == kActionSize, "policy network must output 12 actions");

 public:
  explicit PolicyController(const RobotDescription& robot = kGo1,
                            const PolicyConfig& config = PolicyConfig{}) noexcept
      : core_(robot, config) {
    reset();
  }

  /// Host only: the float network used in InferenceMode::FloatReference.
  void set_float_reference(FloatNetwork* net) noexcept { policy_.set_float_reference(net); }
  bool float_reference_available() const noexcept { return policy_.float_reference_available(); }

  void reset() noexcept override { reset(requested_mode_); }
  /// Reset and select the inference mode; returns the mode in use (fixed point if no float
  /// reference is available).
  InferenceMode reset(InferenceMode mode) noexcept {
    requested_mode_ = mode;
    core_.reset();
    steps_ = 0;
    held_ = Actuation{};
    core_.reference().actuation(held_);
    return policy_.reset(mode);
  }
  InferenceMode mode() const noexcept { return policy_.mode(); }

  void step(const Sensors& sensors, const Commands& commands, Actuation& out) noexcept override {
    if (steps_ % static_cast<std::uint32_t>(Rates::kDecimation) == 0) {
      core_.prepare(sensors, commands, obs_);
      policy_.forward(obs_, action_);
      core_.apply(action_, held_);
    } else if (core_.config().reference_at_control_rate) {
      core_.control_step(sensors, commands, held_);
    }
    ++steps_;
    out = held_;
  }

  const Telemetry& telemetry() const noexcept override { return core_.telemetry(); }
  const PolicyCore& core() const noexcept { return core_; }
  const float* observation() const noexcept { return obs_; }
  const float* action() const noexcept { return action_; }

 private:
  PolicyCore core_;
  NetworkRunner<PolicyModel> policy_{};
  InferenceMode requested_mode_ = InferenceMode::FixedPoint;
  std::uint32_t steps_ = 0;
  Actuation held_{};
  float obs_[kPolicyObsSize] = {};
  float action_[kActionSize] = {};
};

}  // namespace quadfx::fw
