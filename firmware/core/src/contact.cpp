#include "quadfx/fw/contact.hpp"

#include <cmath>
#include <cstring>

#include "quadfx/fw/fastmath.hpp"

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
  // T(x) = (1 + tanh(x / s)) / 2, evaluated as the logistic 1 / (1 + e^(-2x/s)) (the same
  // function) with fw::exp_f: one exp and one division instead of newlib's tanhf (expm1f and
  // a division), the same source on host and target (no libm), and no cancellation in
  // 1 + tanh for negative x. It differs from the float tanh formula by at most ~1e-7 (tested).
  // (One exp per foot with the others as constant multiples, e^(-2(phi - a)/s) =
  // e^(-2 phi/s) e^(2a/s), measured no cheaper: most terms are skipped below anyway.)
  // For |u| >= 10 the tanh formula gives exactly 1 and 0 in float (1 - tanh(10) ~ 4e-9, below
  // half an ulp of 1): kept, the same exact values there and no exp for those terms (about a
  // third of them in a trot). (Inside, the float tanh formula also rounded to 1 in places where
  // the logistic gives 1 - 6e-8.)
  auto T = [s](float x) noexcept {
    const float u = x / s;
    if (u >= 10.0f) return 1.0f;
    if (u <= -10.0f) return 0.0f;
    return 1.0f / (1.0f + exp_f(-2.0f * u));
  };
  const float c = T(phi) * (1.0f - T(phi - duty)) + T(phi - 1.0f) * (1.0f - T(phi - 1.0f - duty));
  // Each product is in [0, 1] and at most one of them is far from 0; clamp the rounding.
  return c < 0.0f ? 0.0f : (c > 1.0f ? 1.0f : c);
}

void ContactSchedule::evaluate(const LegVec& phi, float duty, LegVec& c) const noexcept {
  for (unsigned i = 0; i < static_cast<unsigned>(kNumLegs); ++i) c[i] = (*this)(phi[i], duty);
}

}  // namespace quadfx::fw
