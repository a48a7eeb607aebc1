#include "quadfx/app/failsafe_ladder.hpp"

#include <cmath>

namespace quadfx::app {

FailsafeLadder::FailsafeLadder(const SafetyConfig& config) noexcept
    : config_(config), cos_fall_tilt_(std::cos(config.fall_tilt_rad)) {}

void FailsafeLadder::reset() noexcept {
  mode_ = SafetyMode::Boot;
  missed_streak_ = 0;
  valid_streak_ = 0;
  outage_periods_ = 0;
  counts_ = LadderCounts{};
}

void FailsafeLadder::refuse_run(bool refused) noexcept {
  run_refused_ = refused;
  if (refused) mode_ = SafetyMode::Boot;
}

bool FailsafeLadder::falling(const fw::Sensors& s) const noexcept {
  return !(-s.projected_gravity[2] >= cos_fall_tilt_) || std::fabs(s.omega_body_rad_s[0]) > config_.fall_rate_rad_s ||
         std::fabs(s.omega_body_rad_s[1]) > config_.fall_rate_rad_s;
}

void FailsafeLadder::to_damping(bool fall, bool count_fall) noexcept {
  mode_ = SafetyMode::Damping;
  ++counts_.damping_entries;
  if (fall && count_fall) ++counts_.fall_damping_entries;
}

LadderStep FailsafeLadder::step(bool valid, bool late_valid, const fw::Sensors& last_valid) noexcept {
  const SafetyConfig& cfg = config_;
  LadderStep out;
  if (valid) {
    missed_streak_ = 0;
    ++valid_streak_;
    if (mode_ == SafetyMode::Boot || mode_ == SafetyMode::Damping || mode_ == SafetyMode::Stance) {
      if (valid_streak_ >= cfg.valid_periods_to_run && !(mode_ == SafetyMode::Boot && run_refused_)) {
        if (mode_ == SafetyMode::Damping) ++counts_.recoveries;
        if (mode_ == SafetyMode::Stance) ++counts_.stance_recoveries;
        out.back_to_run = true;
        out.reset_controller = mode_ == SafetyMode::Boot || outage_periods_ >= cfg.reset_after_missed_periods;
        // Blended over as many periods as the outage lasted, at most recovery_blend_periods (a
        // two-period stance barely moved away from the controller's command; frequent short
        // outages must not keep the output tied to a stale one).
        const int total = outage_periods_ < cfg.recovery_blend_periods ? outage_periods_ : cfg.recovery_blend_periods;
        out.blend_periods = mode_ == SafetyMode::Boot ? 0 : total;
        mode_ = SafetyMode::Run;
      }
    } else {
      mode_ = SafetyMode::Run;
    }
  } else {
    ++counts_.missed_periods;
    valid_streak_ = 0;
    ++missed_streak_;
    if (late_valid) missed_streak_ = 1;  // the link is alive: hold, not a further rung
    if (missed_streak_ == 1 && mode_ != SafetyMode::Damping && mode_ != SafetyMode::Stance) outage_periods_ = 0;
    ++outage_periods_;
    const bool stance_ok = outage_periods_ <= cfg.stance_max_periods;
    if (mode_ == SafetyMode::Run || mode_ == SafetyMode::Hold) {
      if (missed_streak_ >= cfg.missed_periods_to_damping) {
        const bool fall = falling(last_valid);
        if (stance_ok && !fall) {
          mode_ = SafetyMode::Stance;
          ++counts_.stance_entries;
          out.entered_stance = true;
        } else {
          to_damping(fall, cfg.stance_max_periods > 0);
        }
      } else {
        mode_ = SafetyMode::Hold;
      }
    } else if (mode_ == SafetyMode::Stance) {
      const bool fall = falling(last_valid);
      if (!stance_ok || fall) to_damping(fall, true);
    }
  }
  if (mode_ == SafetyMode::Hold) ++counts_.hold_periods;
  if (mode_ == SafetyMode::Stance) ++counts_.stance_periods;
  if (mode_ == SafetyMode::Damping) ++counts_.damping_periods;
  out.mode = mode_;
  return out;
}

}  // namespace quadfx::app
