// The closed loop's period, written once for every tool that walks the robot in Bullet:
//
//   for each control period k = 0 .. periods - 1:
//     actuation = actuate(k, world.sensors())     (the board's loop: in process, LoopBridge;
//                                                   over the link protocol, the HIL bridge)
//     world.apply(actuation); world.step()        (physics: PD at every physics step)
//     if (!observe(k, world.truth())) stop        (metrics, time series, replay; bench timing)
//
// quadfx-sim run and sweep (episode.cpp), quadfx-hil (hil/src/hil.cpp) and quadfx-sim bench
// (bench.cpp) run their periods through run_periods(); what differs between them is only what
// they do in `actuate` and `observe`.
#pragma once

#include <cstdint>

#include "quadfx/fw/types.hpp"
#include "quadfx/sim/world.hpp"

namespace quadfx::sim {

/// Runs up to `periods` control periods (contract above). `actuate(std::int64_t k, const
/// fw::Sensors&)` returns the period's fw::Actuation (a reference or a value, used before the
/// next call); `observe(std::int64_t k, const GroundTruth&)` returns false to stop after that
/// period. Returns the number of periods run.
template <class Actuate, class Observe>
std::int64_t run_periods(World& world, std::int64_t periods, Actuate&& actuate, Observe&& observe) {
  for (std::int64_t k = 0; k < periods; ++k) {
    world.apply(actuate(k, world.sensors()));
    world.step();
    if (!observe(k, world.truth())) return k + 1;
  }
  return periods;
}

}  // namespace quadfx::sim
