#include "quadfx/fw/contact.hpp"

#include <cmath>
#include <cstring>

#include "quadfx/fw/fastmath.hpp"
#include "quadfx/fw/joint_lanes.hpp"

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

#if QUADFX_FW_MVE
namespace {

/// 1 / x lane by lane (Helium has no vector division): four VDIVs. (Lanes by vgetq/vsetq, not
/// through an array: GCC 12 may move a scalar reload of an array above the vst1q that wrote it.)
float32x4_t reciprocal_lanes(float32x4_t x) noexcept {
  x = vsetq_lane_f32(1.0f / vgetq_lane_f32(x, 0), x, 0);
  x = vsetq_lane_f32(1.0f / vgetq_lane_f32(x, 1), x, 1);
  x = vsetq_lane_f32(1.0f / vgetq_lane_f32(x, 2), x, 2);
  return vsetq_lane_f32(1.0f / vgetq_lane_f32(x, 3), x, 3);
}

/// T of operator() on four values u = x / s, operation for operation as the scalar code the
/// compiler makes of it on this core (its FMA contractions in exp_f made explicit): the same
/// bits (target test). |u| >= 10 selects the exact 1 or 0; no lane may be NaN.
[[gnu::always_inline]] inline float32x4_t logistic_lanes(float32x4_t u) noexcept {
  constexpr float kLog2e = 1.44269504088896341f, kLn2Hi = 6.93145751953125e-01f,
                  kLn2Lo = 1.42860682030941723e-06f;
  const float32x4_t x = vmulq_n_f32(u, -2.0f);
  const float32x4_t t = vfmaq_n_f32(vdupq_n_f32(detail::kRoundShift), x, kLog2e);
  const float32x4_t kf = vsubq_n_f32(t, detail::kRoundShift);
  const float32x4_t r = vfmsq_f32(vfmsq_f32(x, kf, vdupq_n_f32(kLn2Hi)), kf, vdupq_n_f32(kLn2Lo));
  float32x4_t p = vfmaq_f32(vdupq_n_f32(1.0f / 720.0f), r, vdupq_n_f32(1.0f / 5040.0f));
  p = vfmaq_f32(vdupq_n_f32(1.0f / 120.0f), r, p);
  p = vfmaq_f32(vdupq_n_f32(1.0f / 24.0f), r, p);
  p = vfmaq_f32(vdupq_n_f32(1.0f / 6.0f), r, p);
  p = vfmaq_f32(vdupq_n_f32(0.5f), r, p);
  p = vfmaq_f32(vdupq_n_f32(1.0f), r, p);
  p = vfmaq_f32(vdupq_n_f32(1.0f), r, p);
  // 2^k from the low bits of t (detail::rounded_int(t) + 127, shifted into the exponent).
  const float32x4_t scale =
      vreinterpretq_f32_u32(vshlq_n_u32(vaddq_n_u32(vreinterpretq_u32_f32(t), 127u - 0x4B400000u), 23));
  const float32x4_t logistic = reciprocal_lanes(vaddq_n_f32(vmulq_f32(p, scale), 1.0f));
  const float32x4_t ten = vdupq_n_f32(10.0f);
  const float32x4_t low = vpselq_f32(vdupq_n_f32(0.0f), logistic, vcmpgeq_f32(vnegq_f32(ten), u));
  return vpselq_f32(vdupq_n_f32(1.0f), low, vcmpgeq_f32(u, ten));
}

}  // namespace
#endif

void ContactSchedule::evaluate(const LegVec& phi, float duty, LegVec& c) const noexcept {
#if QUADFX_FW_MVE
  // Helium: the four feet in the lanes, each of the four terms of operator() one vector; the
  // same bits as operator() foot by foot (target test). Binary mode, and a NaN or infinite
  // phase or duty (not seen in a running loop), take the scalar path.
  static_assert(kNumLegs == 4, "one lane per foot");
  bool finite = std::isfinite(duty);
  for (float f : phi) finite &= std::isfinite(f);
  if (mode_ == ContactMode::Tanh && finite) {
    alignas(16) float u[4][4];
    for (unsigned i = 0; i < 4; ++i) {
      u[0][i] = phi[i] / s_;
      u[1][i] = (phi[i] - duty) / s_;
      u[2][i] = (phi[i] - 1.0f) / s_;
      u[3][i] = (phi[i] - 1.0f - duty) / s_;
    }
    const float32x4_t one = vdupq_n_f32(1.0f);
    const float32x4_t a = vmulq_f32(logistic_lanes(lanes::load(u[0])), vsubq_f32(one, logistic_lanes(lanes::load(u[1]))));
    const float32x4_t b = vmulq_f32(logistic_lanes(lanes::load(u[2])), vsubq_f32(one, logistic_lanes(lanes::load(u[3]))));
    float32x4_t v = vaddq_f32(a, b);
    const float32x4_t zero = vdupq_n_f32(0.0f);
    v = vpselq_f32(zero, v, vcmpgtq_f32(zero, v));
    v = vpselq_f32(one, v, vcmpgtq_f32(v, one));
    lanes::store(c.data(), v);
    return;
  }
#endif
  for (unsigned i = 0; i < static_cast<unsigned>(kNumLegs); ++i) c[i] = (*this)(phi[i], duty);
}

}  // namespace quadfx::fw
