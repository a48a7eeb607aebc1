// Desired contact schedule C_i(phi) in [0, 1]: binary or smooth (tanh), same interface.
//
//   binary: C = 1 if phi < d else 0
//   tanh:   C = T(phi) (1 - T(phi - d)) + T(phi - 1) (1 - T(phi - 1 - d)),
//           T(x) = (1 + tanh(x / s)) / 2
// The second term makes the tanh schedule continuous across the wrap phi = 1 -> 0 (touchdown),
// up to the neglected terms of the periodic sum, ~exp(-2 min(d, 1 - d) / s): below 1e-5 at the
// default s for d = 0.5, visible for s above ~0.15.
// walk-these-ways uses the normal CDF with kappa = 0.07 in place of T; tanh matches it at
// s ~ 0.082 (the default). As s -> 0 the tanh schedule tends to the binary one (except at the
// switching points phi = 0 and phi = d, where it is 1/2).
#pragma once

#include <cstdint>

#include "quadfx/fw/types.hpp"

namespace quadfx::fw {

enum class ContactMode : std::uint8_t { Binary = 0, Tanh = 1 };

inline constexpr float kDefaultContactSmoothness = 0.082f;

/// Lower-case name ("binary", "tanh").
const char* contact_mode_name(ContactMode mode) noexcept;
bool parse_contact_mode(const char* name, ContactMode* out) noexcept;

class ContactSchedule {
 public:
  constexpr ContactSchedule() noexcept = default;
  constexpr explicit ContactSchedule(ContactMode mode,
                                     float smoothness = kDefaultContactSmoothness) noexcept
      : mode_(mode), s_(smoothness > 1e-6f ? smoothness : 1e-6f) {}

  /// C(phi) for phase phi in [0, 1) and duty d in (0, 1). Always in [0, 1].
  float operator()(float phi, float duty) const noexcept;

  /// C for every foot.
  void evaluate(const LegVec& phi, float duty, LegVec& c) const noexcept;

  ContactMode mode() const noexcept { return mode_; }
  float smoothness() const noexcept { return s_; }

 private:
  ContactMode mode_ = ContactMode::Tanh;
  float s_ = kDefaultContactSmoothness;
};

}  // namespace quadfx::fw
