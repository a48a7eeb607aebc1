// DecimatingController: the one place that decides which control step runs the networks.
//
// Every Rates::kDecimation-th control step from reset (steps 0, 4, 8, ... at 200 / 50 Hz) is a
// network step: the derived controller runs its layers and writes the held Actuation
// (Derived::network_step). On the other steps the Actuation is held; with
// PolicyConfig::reference_at_control_rate the reference gait is re-evaluated on it first
// (PolicyCore::control_step, on Derived::execution_commands). step() returns the held Actuation.
//
// Callers that must know in advance which step runs the network (the trainer's env, which
// builds the learner's observation before the step that consumes its action) ask
// runs_network_next() instead of counting periods themselves.
//
// CRTP: the derived controller provides
//   void network_step(const Sensors&, const Commands&, Actuation& held) noexcept;
//   Commands execution_commands(const Commands&) const noexcept;  // what control_step sees
// and calls restart() from its reset(). No heap, no virtual call beyond Controller's.
#pragma once

#include <cstdint>

#include "quadfx/fw/policy_core.hpp"

namespace quadfx::fw {

template <class Derived>
class DecimatingController : public Controller {
 public:
  static constexpr std::uint32_t kDecimation = static_cast<std::uint32_t>(Rates::kDecimation);

  void step(const Sensors& sensors, const Commands& commands, Actuation& out) noexcept final {
    Derived& self = static_cast<Derived&>(*this);
    if (runs_network_next()) {
      self.network_step(sensors, commands, held_);
    } else if (core_.config().reference_at_control_rate) {
      core_.control_step(sensors, self.execution_commands(commands), held_);
    }
    ++steps_;
    out = held_;
  }

  /// Whether the next step() is a network step (the Rates::kDecimation-th since reset).
  bool runs_network_next() const noexcept { return steps_ % kDecimation == 0; }
  /// Control steps since reset.
  std::uint32_t control_steps() const noexcept { return steps_; }

  const Telemetry& telemetry() const noexcept final { return core_.telemetry(); }
  const PolicyCore& core() const noexcept { return core_; }

 protected:
  DecimatingController(const RobotDescription& robot, const PolicyConfig& config) noexcept
      : core_(robot, config) {}
  DecimatingController(const DecimatingController&) = default;
  DecimatingController& operator=(const DecimatingController&) = default;
  ~DecimatingController() = default;

  /// The core and the decimation back to their initial state: clock at 0, the next step a
  /// network step, the held Actuation the reference gait's standing command.
  void restart() noexcept {
    core_.reset();
    steps_ = 0;
    held_ = Actuation{};
    core_.reference().actuation(held_);
  }

  PolicyCore core_;

 private:
  std::uint32_t steps_ = 0;
  Actuation held_{};
};

}  // namespace quadfx::fw
