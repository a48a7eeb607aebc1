#include "quadfx/fw/gait.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "quadfx/fw/joint_lanes.hpp"

namespace quadfx::fw {

const char* gait_name(Gait gait) noexcept {
  switch (gait) {
    case Gait::Pronk: return "pronk";
    case Gait::Trot: return "trot";
    case Gait::Pace: return "pace";
    case Gait::Bound: return "bound";
  }
  return "?";
}

bool parse_gait(const char* name, Gait* out) noexcept {
  if (name == nullptr || out == nullptr) return false;
  for (int i = 0; i < kNumGaits; ++i) {
    const Gait g = static_cast<Gait>(i);
    if (std::strcmp(name, gait_name(g)) == 0) {
      *out = g;
      return true;
    }
  }
  return false;
}

namespace {

/// std::floor for finite x, without the libm call (newlib's floorf is ~25 instructions and
/// wrap01 runs ~13 times a policy tick). |x| >= 2^23 is integral already; below, truncation
/// through int32 is exact and one step down fixes negative non-integers. +-0 are returned as
/// they are (truncation would turn -0 into +0, floor keeps -0).
float floor_finite(float x) noexcept {
  if (!(std::fabs(x) < 8388608.0f) || x == 0.0f) return x;
  const float t = static_cast<float>(static_cast<std::int32_t>(x));
  return t > x ? t - 1.0f : t;
}

}  // namespace

float wrap01(float x) noexcept {
  if (!std::isfinite(x)) return 0.0f;
  float r = x - floor_finite(x);
  // floor() of a value just below an integer can round r up to exactly 1.
  if (r >= 1.0f) r = 0.0f;
  if (r < 0.0f) r = 0.0f;
  return r;
}

void GaitClock::reset(float g0, Gait gait) noexcept {
  g_ = wrap01(g0);
  set_gait(gait);
}

void GaitClock::advance(float freq_hz, float dt_s, Gait gait) noexcept {
  g_ = wrap01(g_ + freq_hz * dt_s);
  if (transition_rate_ <= 0.0f) {
    set_gait(gait);
    return;
  }
  gait_ = gait;
  const GaitOffsets target = gait_offsets(gait);
  const float max_step = transition_rate_ * (dt_s > 0.0f ? dt_s : 0.0f);
  for (unsigned i = 0; i < static_cast<unsigned>(kNumLegs); ++i) {
    // At the target already (every step but those of a transition): the steps below would
    // leave it unchanged (d = 0, wrap01 of a value in [0, 1) is that value).
    if (offset_[i] == target.cycle_fraction[i]) continue;
    // Signed shortest difference on the circle, in (-0.5, 0.5].
    float d = wrap01(target.cycle_fraction[i] - offset_[i]);
    if (d > 0.5f) d -= 1.0f;
    if (d > max_step) d = max_step;
    if (d < -max_step) d = -max_step;
    offset_[i] = wrap01(offset_[i] + d);
    // Snap when within rounding of the target.
    float rest = wrap01(target.cycle_fraction[i] - offset_[i]);
    if (rest > 0.5f) rest -= 1.0f;
    if (rest < 1e-6f && rest > -1e-6f) offset_[i] = target.cycle_fraction[i];
  }
  update_phases();
}

void GaitClock::set_gait(Gait gait) noexcept {
  gait_ = gait;
  offset_ = gait_offsets(gait).cycle_fraction;
  update_phases();
}

void GaitClock::update_phases() noexcept {
#if QUADFX_FW_MVE
  // Helium: wrap01 in the four lanes, the same operations (sum, truncation, compares,
  // subtraction; the same bits: target test). A non-finite phase takes the scalar path.
  static_assert(kNumLegs == 4, "one lane per foot");
  const float32x4_t x = vaddq_n_f32(lanes::load(offset_.data()), g_);
  const float32x4_t ax = vabsq_f32(x);
  if (vcmpgeq_f32(vdupq_n_f32(std::numeric_limits<float>::max()), ax) == 0xFFFF) {
    // floor_finite: truncation, one down where that rounded up; x itself at |x| >= 2^23 and +-0.
    const float32x4_t t = vcvtq_f32_s32(vcvtq_s32_f32(x));
    float32x4_t fl = vpselq_f32(vsubq_n_f32(t, 1.0f), t, vcmpgtq_f32(t, x));
    fl = vpselq_f32(fl, x, vcmpgtq_f32(vdupq_n_f32(8388608.0f), ax));
    fl = vpselq_f32(x, fl, vcmpeqq_n_f32(x, 0.0f));
    const float32x4_t zero = vdupq_n_f32(0.0f);
    float32x4_t r = vsubq_f32(x, fl);
    r = vpselq_f32(zero, r, vcmpgeq_n_f32(r, 1.0f));
    lanes::store(phi_.data(), vpselq_f32(zero, r, vcmpgtq_f32(zero, r)));
    return;
  }
#endif
  for (unsigned i = 0; i < static_cast<unsigned>(kNumLegs); ++i) phi_[i] = wrap01(g_ + offset_[i]);
}

}  // namespace quadfx::fw
