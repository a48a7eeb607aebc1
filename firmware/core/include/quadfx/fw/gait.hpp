// Gait clock and the four gaits of the paper's Table 1 (walk-these-ways style).
//
//   g      <- (g + f * dt) mod 1                       once per update (policy step)
//   phi_i   = (g + theta_i / (2 pi)) mod 1              per foot, (FL, FR, RL, RR)
//   stance while phi_i < d (duty), swing for d <= phi_i < 1
//
// theta = (0, theta1, theta2, theta3) for (FL, FR, RL, RR):
//   pronk (0, 0, 0, 0)   trot (0, pi, pi, 0)   pace (0, pi, 0, pi)   bound (0, 0, pi, pi)
// Phases are kept as fractions of a cycle (theta / 2 pi), so the tables are exact in float.
#pragma once

#include "quadfx/fw/types.hpp"

namespace quadfx::fw {

/// Phase offsets theta_i / (2 pi) of one gait, as fractions of a cycle, (FL, FR, RL, RR).
struct GaitOffsets {
  LegVec cycle_fraction;
};

/// Table 1: offsets for a gait (FL is always 0).
constexpr GaitOffsets gait_offsets(Gait gait) noexcept {
  switch (gait) {
    case Gait::Pronk: return {{0.0f, 0.0f, 0.0f, 0.0f}};
    case Gait::Trot:  return {{0.0f, 0.5f, 0.5f, 0.0f}};
    case Gait::Pace:  return {{0.0f, 0.5f, 0.0f, 0.5f}};
    case Gait::Bound: return {{0.0f, 0.0f, 0.5f, 0.5f}};
  }
  return {{0.0f, 0.0f, 0.0f, 0.0f}};
}

/// Lower-case name ("pronk", "trot", "pace", "bound").
const char* gait_name(Gait gait) noexcept;
/// Parses a lower-case gait name; returns false (and leaves *out alone) for anything else.
bool parse_gait(const char* name, Gait* out) noexcept;

/// Wraps x into [0, 1).
float wrap01(float x) noexcept;

/// The gait clock. Holds the global phase g in [0, 1) and the per-foot phases.
class GaitClock {
 public:
  GaitClock() noexcept { reset(); }

  /// g = g0 (wrapped); feet phases recomputed for `gait`.
  void reset(float g0 = 0.0f, Gait gait = Gait::Trot) noexcept;

  /// g <- (g + freq_hz * dt_s) mod 1, then phi_i = (g + theta_i) mod 1 for `gait`.
  void advance(float freq_hz, float dt_s, Gait gait) noexcept;

  /// Recompute phi_i for `gait` without advancing g (e.g. when the gait command changes).
  /// Jumps straight to the gait's offsets, whatever the transition rate.
  void set_gait(Gait gait) noexcept;

  /// How fast advance() moves the offsets to a new gait's, in cycles per second (each foot's
  /// offset slides along the shorter way round). 0 (default): at once, phases jump.
  void set_transition_rate(float cycles_per_s) noexcept {
    transition_rate_ = cycles_per_s > 0.0f ? cycles_per_s : 0.0f;
  }
  /// Current offsets theta_i / 2 pi (equal to gait_offsets(gait()) once a transition is over).
  const LegVec& offsets() const noexcept { return offset_; }

  float global_phase() const noexcept { return g_; }
  const LegVec& foot_phase() const noexcept { return phi_; }
  float foot_phase(int leg) const noexcept { return phi_[static_cast<unsigned>(leg)]; }
  Gait gait() const noexcept { return gait_; }

  /// Stance while phi < duty.
  static bool in_stance(float phi, float duty) noexcept { return phi < duty; }

 private:
  void update_phases() noexcept;

  float g_ = 0.0f;
  LegVec phi_{};
  LegVec offset_{};
  float transition_rate_ = 0.0f;
  Gait gait_ = Gait::Trot;
};

}  // namespace quadfx::fw
