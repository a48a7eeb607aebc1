// The simulator's bridge to the board's control loop: the only way quadfx-sim runs a controller.
//
//   World::sensors() + Commands -> app::ControlLoop::run_period(sensors, commands, tick)
//        (sensor checks, watchdog, command clamps, Controller::step, actuation clamps)
//   -> Actuation -> World::apply
//
// In process and without framing; the HIL bridge runs the same ControlLoop through the link
// protocol instead (host_sim/hil). Every figure quadfx-sim reports has gone through the
// supervisor the board runs.
#pragma once

#include <cstdint>

#include "quadfx/app/control_loop.hpp"
#include "quadfx/fw/robot.hpp"
#include "quadfx/fw/types.hpp"

namespace quadfx::sim {

class LoopBridge {
 public:
  /// `controller` and `robot` must outlive the bridge. Starts in Boot (ControlLoop::reset).
  LoopBridge(fw::Controller& controller, const fw::RobotDescription& robot,
             const app::LoopConfig& config = app::LoopConfig{}) noexcept
      : loop_(controller, robot, nullptr, nullptr, config) {}
  LoopBridge(const LoopBridge&) = delete;
  LoopBridge& operator=(const LoopBridge&) = delete;

  /// Back to Boot: counters, controller and tick reset.
  void reset() noexcept {
    loop_.reset();
    tick_ = 0;
  }
  /// One control period.
  const fw::Actuation& step(const fw::Sensors& sensors, const fw::Commands& commands) noexcept {
    return loop_.run_period(sensors, commands, ++tick_);
  }
  /// The controller's telemetry after the last period.
  const fw::Telemetry& telemetry() const noexcept { return loop_.last_telemetry().telemetry; }
  const app::ControlLoop& loop() const noexcept { return loop_; }

 private:
  app::ControlLoop loop_;
  std::uint32_t tick_ = 0;
};

}  // namespace quadfx::sim
