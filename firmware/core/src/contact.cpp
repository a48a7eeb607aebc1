#include "quadfx/fw/contact.hpp"

#include <cmath>
#include <cstring>

namespace quadfx::fw {

const char* contact_mode_name(ContactMode mode) noexcept {
  return mode == ContactMode::Binary ? "binary" : "tanh";
}

bool parse_contact_mode(const char* name, ContactMode* out) noexcept {
  if (name == nullptr || out == nullptr) return false;
  if (std::strcmp(name, "binary") == 0) {
    *out = ContactMode::Binary;
    return true;
  }
  if (std::strcmp(name, "tanh") == 0) {
    *out = ContactMode::Tanh;
    return true;
  }
  return false;
}

float ContactSchedule::operator()(float phi, float duty) const noexcept {
  if (mode_ == ContactMode::Binary) return phi < duty ? 1.0f : 0.0f;
  const float s = s_;
  // tanh(u) rounds to exactly +-1 in float for |u| >= 10 (1 - tanh(10) ~ 4e-9, below half an
  // ulp of 1): skip the call there (same result, about a third of the calls in a trot).
  auto T = [s](float x) noexcept {
    const float u = x / s;
    if (u >= 10.0f) return 1.0f;
    if (u <= -10.0f) return 0.0f;
    return 0.5f * (1.0f + std::tanh(u));
  };
  const float c = T(phi) * (1.0f - T(phi - duty)) + T(phi - 1.0f) * (1.0f - T(phi - 1.0f - duty));
  // Each product is in [0, 1] and at most one of them is far from 0; clamp the rounding.
  return c < 0.0f ? 0.0f : (c > 1.0f ? 1.0f : c);
}

void ContactSchedule::evaluate(const LegVec& phi, float duty, LegVec& c) const noexcept {
  for (unsigned i = 0; i < static_cast<unsigned>(kNumLegs); ++i) c[i] = (*this)(phi[i], duty);
}

}  // namespace quadfx::fw
