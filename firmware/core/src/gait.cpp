#include "quadfx/fw/gait.hpp"

#include <cmath>
#include <cstring>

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

float wrap01(float x) noexcept {
  if (!std::isfinite(x)) return 0.0f;
  float r = x - std::floor(x);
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
  set_gait(gait);
}

void GaitClock::set_gait(Gait gait) noexcept {
  gait_ = gait;
  const GaitOffsets off = gait_offsets(gait);
  for (int i = 0; i < kNumLegs; ++i) {
    const auto k = static_cast<unsigned>(i);
    phi_[k] = wrap01(g_ + off.cycle_fraction[k]);
  }
}

}  // namespace quadfx::fw
