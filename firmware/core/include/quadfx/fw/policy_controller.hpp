// PolicyController: the execution layer alone (learned policy at a fixed CoM height).
//
// Every Rates::kDecimation-th control step (50 Hz at 200 Hz; decimating_controller.hpp):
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

#include "quadfx/fw/decimating_controller.hpp"
#include "quadfx/fw/network.hpp"

namespace quadfx::fw {

template <class PolicyModel>
class PolicyController final : public DecimatingController<PolicyController<PolicyModel>> {
  using Base = DecimatingController<PolicyController<PolicyModel>>;
  friend Base;
  static_assert(PolicyModel::kInputSize == kPolicyObsSize,
                "policy network input must be the 58-float observation (observation.hpp)");
  static_assert(PolicyModel::kOutputSize == kActionSize, "policy network must output 12 actions");

 public:
  explicit PolicyController(const RobotDescription& robot = kGo1,
                            const PolicyConfig& config = PolicyConfig{}) noexcept
      : Base(robot, config) {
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
    Base::restart();
    return policy_.reset(mode);
  }
  InferenceMode mode() const noexcept { return policy_.mode(); }

  const float* observation() const noexcept { return obs_; }
  const float* action() const noexcept { return action_; }

 private:
  // DecimatingController's hooks.
  void network_step(const Sensors& sensors, const Commands& commands, Actuation& held) noexcept {
    core_.prepare(sensors, commands, obs_);
    policy_.forward(obs_, action_);
    core_.apply(action_, held);
  }
  const Commands& execution_commands(const Commands& commands) const noexcept { return commands; }

  using Base::core_;
  NetworkRunner<PolicyModel> policy_{};
  InferenceMode requested_mode_ = InferenceMode::FixedPoint;
  float obs_[kPolicyObsSize] = {};
  float action_[kActionSize] = {};
};

}  // namespace quadfx::fw
