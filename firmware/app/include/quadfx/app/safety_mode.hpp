// The rungs of the board's failsafe ladder (app::FailsafeLadder, failsafe_ladder.hpp is the
// state machine that moves between them). The link carries the current rung as one byte in
// every Actuation frame (link::ActuationFrame::mode, the value below); it does not define it.
// Dependency free, so the link (firmware/link) can name the type it carries.
#pragma once

#include <cstdint>

namespace quadfx::app {

enum class SafetyMode : std::uint8_t {
  Boot = 0,     // no valid sensor frame yet (or the boot self-test failed): damping output
  Run = 1,      // controller output (clamped)
  Hold = 2,     // one period without a valid frame: controller on the last valid frame
  Damping = 3,  // outage beyond what the stance bridges, or falling: kp 0, kd damping, no torque
  Stance = 4,   // two or more periods without a valid frame: a standing pose held on the last
                // valid state (gains ramped, torques limited), up to stance_max_periods
};
/// The largest value a mode byte may have.
inline constexpr SafetyMode kLastSafetyMode = SafetyMode::Stance;

/// Short, stable names (logs, summaries).
constexpr const char* safety_mode_name(SafetyMode m) noexcept {
  switch (m) {
    case SafetyMode::Boot: return "boot";
    case SafetyMode::Run: return "run";
    case SafetyMode::Hold: return "hold";
    case SafetyMode::Damping: return "damping";
    case SafetyMode::Stance: return "stance";
  }
  return "?";
}

}  // namespace quadfx::app
