// The failsafe ladder: the state machine that owns the board's safety modes (safety_mode.hpp).
// One step per control period, on what the period's input was:
//
//   valid       a fresh valid sensor frame for this period
//   late_valid  no fresh one, but a valid frame for an earlier period arrived (the link is
//               alive, its data one period old)
//   last_valid  the last valid sensor state (after a late_valid frame: that frame's)
//
// Rungs (firmware/app/README.md, "Failsafe ladder"): Boot until valid_periods_to_run valid
// periods (for ever when run is refused: the boot self-test failed); Run; Hold for one period
// without a valid frame; Stance after missed_periods_to_damping such periods when the last
// valid state is not falling, up to stance_max_periods missed periods in all; Damping beyond,
// or at once when the last valid state shows the body falling (tilt above fall_tilt_rad or a
// roll / pitch rate above fall_rate_rad_s). A late valid frame restarts the watchdog (Hold, not
// a further rung) and never ends Stance or Damping. valid_periods_to_run valid periods in a
// row end Boot, Stance and Damping: back to Run, the controller reset after Boot or after an
// outage of reset_after_missed_periods or more, the output blended from the failsafe one over
// as many periods as the outage lasted, at most recovery_blend_periods.
//
// The ladder decides; ControlLoop acts on the decision (LadderStep): it steps, resets and
// blends the controller, builds the stance and damping outputs. The ladder counts its own
// events (LadderCounts); the loop reports them in link::StatusCounters. No heap, no blocking;
// runs in the period's context only.
#pragma once

#include <cstdint>

#include "quadfx/app/safety.hpp"
#include "quadfx/app/safety_mode.hpp"
#include "quadfx/fw/types.hpp"

namespace quadfx::app {

/// What one step of the ladder decided.
struct LadderStep {
  SafetyMode mode = SafetyMode::Boot;  // the rung of this period
  /// From Boot, Stance or Damping back to Run this period.
  bool back_to_run = false;
  /// With back_to_run: reset the controller (after Boot, or after a long outage).
  bool reset_controller = false;
  /// With back_to_run: periods over which the output is blended from the last failsafe
  /// output to the controller's (0 from Boot).
  int blend_periods = 0;
  /// Stance entered this period (the loop keeps the last command and the gait phase).
  bool entered_stance = false;
};

/// The ladder's events since reset() (the link::StatusCounter of the same name).
struct LadderCounts {
  std::uint32_t missed_periods = 0;
  std::uint32_t hold_periods = 0;
  std::uint32_t stance_entries = 0;
  std::uint32_t stance_periods = 0;
  std::uint32_t stance_recoveries = 0;
  std::uint32_t damping_entries = 0;
  std::uint32_t damping_periods = 0;
  std::uint32_t fall_damping_entries = 0;
  std::uint32_t recoveries = 0;  // damping -> run
};

class FailsafeLadder {
 public:
  /// `config` is copied.
  explicit FailsafeLadder(const SafetyConfig& config) noexcept;

  /// Back to Boot, streaks and counts cleared (a refused run stays refused).
  void reset() noexcept;
  /// With `refused` the ladder never leaves Boot; it goes back to Boot at once.
  void refuse_run(bool refused) noexcept;
  bool run_refused() const noexcept { return run_refused_; }

  /// One control period (the contract at the top of this file).
  LadderStep step(bool valid, bool late_valid, const fw::Sensors& last_valid) noexcept;

  /// Whether a state shows the body falling: tilt above fall_tilt_rad (projected gravity is
  /// a unit vector, so -g_z is the cosine of the tilt) or |roll / pitch rate| above
  /// fall_rate_rad_s.
  bool falling(const fw::Sensors& s) const noexcept;

  SafetyMode mode() const noexcept { return mode_; }
  /// Missed periods of the current (or the last) outage.
  int outage_periods() const noexcept { return outage_periods_; }
  const LadderCounts& counts() const noexcept { return counts_; }

 private:
  void to_damping(bool fall, bool count_fall) noexcept;

  SafetyConfig config_;
  float cos_fall_tilt_;
  SafetyMode mode_ = SafetyMode::Boot;
  int missed_streak_ = 0;
  int valid_streak_ = 0;
  int outage_periods_ = 0;
  bool run_refused_ = false;
  LadderCounts counts_{};
};

}  // namespace quadfx::app
