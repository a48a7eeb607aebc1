#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>

#include "quadfx/fw/contact.hpp"
#include "quadfx/fw/fastmath.hpp"
#include "quadfx/fw/gait.hpp"

namespace quadfx::fw {
namespace {

constexpr int FL = 0, FR = 1, RL = 2, RR = 3;

// Phase difference in cycles, in [0, 0.5].
float phase_distance(float a, float b) {
  float d = std::fabs(a - b);
  d = d - std::floor(d);
  return d > 0.5f ? 1.0f - d : d;
}

TEST(GaitClock, PhaseRelationsOfEachGait) {
  // Expected in-phase groups (Table 1).
  auto same = [](Gait g, int a, int b) {
    switch (g) {
      case Gait::Pronk: return true;
      case Gait::Trot: return (a == FL || a == RR) == (b == FL || b == RR);   // diagonals
      case Gait::Pace: return (a == FL || a == RL) == (b == FL || b == RL);   // lateral pairs
      case Gait::Bound: return (a == FL || a == FR) == (b == FL || b == FR);  // front / rear
    }
    return false;
  };
  for (int gi = 0; gi < kNumGaits; ++gi) {
    const Gait g = static_cast<Gait>(gi);
    GaitClock clock;
    clock.reset(0.0f, g);
    for (int step = 0; step < 137; ++step) {
      clock.advance(2.7f, 0.02f, g);
      const LegVec& phi = clock.foot_phase();
      for (int a = 0; a < 4; ++a) {
        EXPECT_GE(phi[a], 0.0f);
        EXPECT_LT(phi[a], 1.0f);
        for (int b = 0; b < 4; ++b) {
          const float d = phase_distance(phi[a], phi[b]);
          if (same(g, a, b)) {
            EXPECT_NEAR(d, 0.0f, 1e-5f) << gait_name(g) << " " << a << " " << b;
          } else {
            EXPECT_NEAR(d, 0.5f, 1e-5f) << gait_name(g) << " " << a << " " << b;
          }
        }
      }
      // Stance: the in-phase group is in stance together, the other one swings (d = 0.5).
      if (g == Gait::Trot) {
        EXPECT_EQ(GaitClock::in_stance(phi[FL], 0.5f), GaitClock::in_stance(phi[RR], 0.5f));
        EXPECT_NE(GaitClock::in_stance(phi[FL], 0.5f), GaitClock::in_stance(phi[FR], 0.5f));
      }
    }
  }
}

TEST(GaitClock, OneCycleTakesOneOverF) {
  for (float f : {1.5f, 2.0f, 3.0f, 4.0f}) {
    GaitClock clock;
    clock.reset(0.0f, Gait::Trot);
    const float dt = 0.005f;
    // Count wraps of the global phase over 10 s: 10 f cycles.
    int wraps = 0;
    float prev = clock.global_phase();
    const int steps = static_cast<int>(std::lround(10.0f / dt));
    for (int i = 0; i < steps; ++i) {
      clock.advance(f, dt, Gait::Trot);
      if (clock.global_phase() < prev) ++wraps;
      prev = clock.global_phase();
    }
    EXPECT_NEAR(static_cast<float>(wraps), 10.0f * f, 1.0f) << "f " << f;
    // And g itself after 1/(4f) s is 1/4.
    GaitClock c2;
    c2.reset(0.0f, Gait::Trot);
    c2.advance(f, 0.25f / f, Gait::Trot);
    EXPECT_NEAR(c2.global_phase(), 0.25f, 1e-6f);
    EXPECT_NEAR(c2.foot_phase(FR), 0.75f, 1e-6f);
  }
}

TEST(GaitClock, WrapStaysInUnitInterval) {
  EXPECT_EQ(wrap01(1.0f), 0.0f);
  EXPECT_NEAR(wrap01(-0.25f), 0.75f, 1e-7f);
  EXPECT_NEAR(wrap01(3.5f), 0.5f, 1e-7f);
  EXPECT_LT(wrap01(-1e-9f), 1.0f);
  EXPECT_EQ(wrap01(NAN), 0.0f);
}

TEST(GaitNames, RoundTrip) {
  for (int i = 0; i < kNumGaits; ++i) {
    Gait g{};
    ASSERT_TRUE(parse_gait(gait_name(static_cast<Gait>(i)), &g));
    EXPECT_EQ(static_cast<int>(g), i);
  }
  Gait g = Gait::Pace;
  EXPECT_FALSE(parse_gait("gallop", &g));
  EXPECT_EQ(g, Gait::Pace);
}

TEST(ContactSchedule, BinaryIsStanceIndicator) {
  const ContactSchedule bin(ContactMode::Binary);
  EXPECT_EQ(bin(0.0f, 0.5f), 1.0f);
  EXPECT_EQ(bin(0.49f, 0.5f), 1.0f);
  EXPECT_EQ(bin(0.5f, 0.5f), 0.0f);
  EXPECT_EQ(bin(0.99f, 0.5f), 0.0f);
  EXPECT_EQ(bin(0.3f, 0.25f), 0.0f);
}

TEST(ContactSchedule, TanhKnownValues) {
  const ContactSchedule th(ContactMode::Tanh, 0.082f);
  // Mid-stance and mid-swing are nearly binary.
  EXPECT_NEAR(th(0.25f, 0.5f), 1.0f, 5e-3f);
  EXPECT_NEAR(th(0.75f, 0.5f), 0.0f, 5e-3f);
  EXPECT_GT(th(0.25f, 0.5f), 0.99f);
  // At lift-off the value is one half, by symmetry of T.
  EXPECT_NEAR(th(0.5f, 0.5f), 0.5f, 1e-3f);
  // Touchdown (phi = 0 and phi -> 1) also one half.
  EXPECT_NEAR(th(0.0f, 0.5f), 0.5f, 1e-3f);
  EXPECT_NEAR(th(0.99999f, 0.5f), 0.5f, 1e-3f);
  // A value from the formula: phi 0.1, d 0.5, s 0.082.
  auto T = [](double x) { return 0.5 * (1.0 + std::tanh(x / 0.082)); };
  const double expect = T(0.1) * (1 - T(0.1 - 0.5)) + T(0.1 - 1) * (1 - T(0.1 - 1.5));
  EXPECT_NEAR(th(0.1f, 0.5f), expect, 1e-5);
}

TEST(ContactSchedule, BothInUnitIntervalAndTanhContinuous) {
  for (float s : {0.01f, 0.05f, 0.082f, 0.2f, 0.5f}) {
    const ContactSchedule th(ContactMode::Tanh, s);
    const ContactSchedule bin(ContactMode::Binary);
    float prev = th(0.0f, 0.5f);
    const float dphi = 1e-4f;
    // Largest slope of C is about 1/(2s); a step of dphi moves it at most ~dphi/(2s).
    const float max_jump = 1.2f * dphi / (2.0f * s) + 1e-5f;
    for (float phi = dphi; phi < 1.0f; phi += dphi) {
      for (float d : {0.3f, 0.5f, 0.7f}) {
        const float c = th(phi, d), b = bin(phi, d);
        EXPECT_GE(c, 0.0f);
        EXPECT_LE(c, 1.0f);
        EXPECT_TRUE(b == 0.0f || b == 1.0f);
      }
      const float c = th(phi, 0.5f);
      EXPECT_LT(std::fabs(c - prev), max_jump) << "s " << s << " phi " << phi;
      prev = c;
    }
    // Across the wrap 1 -> 0 too, up to the two-term truncation ~exp(-2 d / s) (s <= 0.1).
    if (s <= 0.1f) {
      EXPECT_LT(std::fabs(th(0.99995f, 0.5f) - th(0.0f, 0.5f)), max_jump) << s;
    }
  }
}

TEST(ContactSchedule, TanhTendsToBinaryAsSmoothnessVanishes) {
  const ContactSchedule bin(ContactMode::Binary);
  float prev_err = 1e9f;
  for (float s : {0.2f, 0.1f, 0.05f, 0.01f, 0.001f}) {
    const ContactSchedule th(ContactMode::Tanh, s);
    // Mean absolute difference over phase (switching points excluded by the grid).
    double err = 0.0;
    int n = 0;
    for (float phi = 0.0005f; phi < 1.0f; phi += 0.001f, ++n) {
      err += std::fabs(th(phi, 0.5f) - bin(phi, 0.5f));
    }
    err /= n;
    EXPECT_LT(err, prev_err);
    prev_err = static_cast<float>(err);
  }
  EXPECT_LT(prev_err, 2e-3f);
  // Pointwise away from the switches.
  const ContactSchedule sharp(ContactMode::Tanh, 1e-3f);
  for (float phi : {0.02f, 0.2f, 0.48f, 0.52f, 0.8f, 0.98f}) {
    EXPECT_NEAR(sharp(phi, 0.5f), bin(phi, 0.5f), 1e-4f) << phi;
  }
}

TEST(ContactSchedule, NamesRoundTrip) {
  ContactMode m{};
  ASSERT_TRUE(parse_contact_mode("binary", &m));
  EXPECT_EQ(m, ContactMode::Binary);
  ASSERT_TRUE(parse_contact_mode(contact_mode_name(ContactMode::Tanh), &m));
  EXPECT_EQ(m, ContactMode::Tanh);
  EXPECT_FALSE(parse_contact_mode("soft", &m));
}

}  // namespace
}  // namespace quadfx::fw

namespace quadfx::fw {
namespace {

TEST(GaitClock, TransitionRateSlidesOffsetsTheShortWay) {
  GaitClock clock;
  clock.set_transition_rate(2.0f);  // half a cycle in 0.25 s
  clock.reset(0.0f, Gait::Pronk);
  // Pronk -> trot: FR and RL must move by half a cycle, FL and RR stay.
  const float dt = 0.005f;
  for (int i = 0; i < 25; ++i) clock.advance(2.0f, dt, Gait::Trot);  // 0.125 s
  EXPECT_EQ(clock.gait(), Gait::Trot);
  EXPECT_NEAR(clock.offsets()[1], 0.25f, 1e-5f);
  EXPECT_NEAR(clock.offsets()[2], 0.25f, 1e-5f);
  EXPECT_EQ(clock.offsets()[0], 0.0f);
  EXPECT_EQ(clock.offsets()[3], 0.0f);
  // Phases stay continuous: each step moves a phase by f dt + at most rate dt.
  float prev = clock.foot_phase(1);
  for (int i = 0; i < 40; ++i) {
    clock.advance(2.0f, dt, Gait::Trot);
    float d = clock.foot_phase(1) - prev;
    d -= std::floor(d + 0.5f);
    EXPECT_LE(std::fabs(d), (2.0f + 2.0f) * dt + 1e-5f);
    prev = clock.foot_phase(1);
  }
  EXPECT_FLOAT_EQ(clock.offsets()[1], 0.5f);
  // Trot -> pace: RL 0.5 -> 0 and RR 0 -> 0.5, each the shorter way (|0.5| either way).
  for (int i = 0; i < 200; ++i) clock.advance(2.0f, dt, Gait::Pace);
  const GaitOffsets pace = gait_offsets(Gait::Pace);
  for (int leg = 0; leg < kNumLegs; ++leg) {
    EXPECT_FLOAT_EQ(clock.offsets()[leg], pace.cycle_fraction[leg]) << leg;
  }
  // Default (rate 0) jumps at once.
  GaitClock c3;
  c3.reset(0.0f, Gait::Pronk);
  c3.advance(2.0f, dt, Gait::Bound);
  EXPECT_FLOAT_EQ(c3.offsets()[2], 0.5f);
}

}  // namespace
}  // namespace quadfx::fw

// ---- the cheaper policy-tick maths: same values as the libm formulas they replace

namespace quadfx::fw {
namespace {

float reference_wrap01(float x) {  // wrap01 as it was, with libm's floor
  if (!std::isfinite(x)) return 0.0f;
  float r = x - std::floor(x);
  if (r >= 1.0f) r = 0.0f;
  if (r < 0.0f) r = 0.0f;
  return r;
}

std::uint32_t bits_of(float x) {
  std::uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

TEST(GaitClock, Wrap01BitIdenticalToLibmFloor) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> small(-3.0f, 3.0f), wide(-2e7f, 2e7f);
  std::vector<float> xs = {0.0f, -0.0f, 1.0f, -1.0f, 0.5f, -0.5f, 0.99999994f, -1e-9f, 1e-9f,
                           8388607.5f, -8388607.5f, 8388608.0f, -8388609.0f, 3e9f, -3e9f,
                           INFINITY, -INFINITY, NAN};
  for (int i = 0; i < 200000; ++i) xs.push_back(i % 2 ? small(rng) : wide(rng));
  for (float x : xs) ASSERT_EQ(bits_of(wrap01(x)), bits_of(reference_wrap01(x))) << x;
}

// GaitClock::advance as it was (every foot through the transition steps), for comparison.
struct ReferenceClock {
  float g = 0.0f;
  LegVec offset{}, phi{};
  void advance(float freq_hz, float dt_s, Gait gait, float rate) {
    g = reference_wrap01(g + freq_hz * dt_s);
    const GaitOffsets target = gait_offsets(gait);
    const float max_step = rate * dt_s;
    for (unsigned i = 0; i < 4; ++i) {
      float d = reference_wrap01(target.cycle_fraction[i] - offset[i]);
      if (d > 0.5f) d -= 1.0f;
      if (d > max_step) d = max_step;
      if (d < -max_step) d = -max_step;
      offset[i] = reference_wrap01(offset[i] + d);
      float rest = reference_wrap01(target.cycle_fraction[i] - offset[i]);
      if (rest > 0.5f) rest -= 1.0f;
      if (rest < 1e-6f && rest > -1e-6f) offset[i] = target.cycle_fraction[i];
    }
    for (unsigned i = 0; i < 4; ++i) phi[i] = reference_wrap01(g + offset[i]);
  }
};

TEST(GaitClock, AdvanceBitIdenticalToEveryFootStepped) {
  GaitClock a;
  a.set_transition_rate(2.0f);
  a.reset(0.3f, Gait::Trot);
  ReferenceClock r;
  r.g = a.global_phase();
  r.offset = a.offsets();
  const Gait seq[] = {Gait::Trot, Gait::Pace, Gait::Bound, Gait::Pronk, Gait::Trot, Gait::Pace};
  for (Gait g : seq) {
    for (int k = 0; k < 150; ++k) {
      const float f = 1.5f + 0.01f * static_cast<float>(k % 7);
      a.advance(f, 0.005f, g);
      r.advance(f, 0.005f, g, 2.0f);
      for (unsigned leg = 0; leg < 4; ++leg) {
        ASSERT_EQ(bits_of(a.foot_phase()[leg]), bits_of(r.phi[leg])) << "leg " << leg << " step " << k;
        ASSERT_EQ(bits_of(a.offsets()[leg]), bits_of(r.offset[leg]));
      }
    }
    for (unsigned leg = 0; leg < 4; ++leg) EXPECT_EQ(a.offsets()[leg], gait_offsets(g).cycle_fraction[leg]);
  }
}

TEST(ContactSchedule, LogisticWithinToleranceOfFloatTanhFormula) {
  // The schedule as it was (float tanh) against the logistic form, and both against double.
  for (float s : {0.01f, 0.05f, 0.082f, 0.2f}) {
    const ContactSchedule th(ContactMode::Tanh, s);
    auto T = [s](float x) {
      const float u = x / s;
      if (u >= 10.0f) return 1.0f;
      if (u <= -10.0f) return 0.0f;
      return 0.5f * (1.0f + std::tanh(u));
    };
    auto Td = [s](double x) { return 0.5 * (1.0 + std::tanh(x / s)); };
    double worst_float = 0.0, worst_double = 0.0;
    for (float d : {0.2f, 0.35f, 0.5f, 0.7f, 0.8f}) {
      for (int i = 0; i < 20000; ++i) {
        const float phi = static_cast<float>(i) / 20000.0f;
        float c0 = T(phi) * (1.0f - T(phi - d)) + T(phi - 1.0f) * (1.0f - T(phi - 1.0f - d));
        c0 = c0 < 0.0f ? 0.0f : (c0 > 1.0f ? 1.0f : c0);
        const double cd = Td(phi) * (1 - Td(phi - d)) + Td(phi - 1.0) * (1 - Td(phi - 1.0 - d));
        const float c = th(phi, d);
        worst_float = std::max(worst_float, static_cast<double>(std::fabs(c - c0)));
        worst_double = std::max(worst_double, std::fabs(static_cast<double>(c) - cd));
        // The |x/s| >= 10 cut is kept: where every term is cut, the values are the exact
        // 0 and 1 they were (inside, the float tanh formula rounds to 1 where the logistic
        // gives 1 - 6e-8, within the tolerance below).
        const bool all_cut = std::fabs(phi / s) >= 10.0f && std::fabs((phi - d) / s) >= 10.0f &&
                             std::fabs((phi - 1.0f) / s) >= 10.0f && std::fabs((phi - 1.0f - d) / s) >= 10.0f;
        if (all_cut) {
          ASSERT_EQ(c, c0) << "phi " << phi;
        }
      }
    }
    EXPECT_LT(worst_float, 2.5e-7) << "s " << s;
    EXPECT_LT(worst_double, 2e-7) << "s " << s;
  }
}

TEST(FastMath, ExpWithinTwoUlpOfDouble) {
  int worst = 0;
  for (int i = -870000; i <= 870000; i += 7) {
    const float x = static_cast<float>(i) * 1e-4f;
    const float e = exp_f(x);
    const float ref = static_cast<float>(std::exp(static_cast<double>(x)));
    const int ulps = std::abs(static_cast<int>(bits_of(e)) - static_cast<int>(bits_of(ref)));
    worst = std::max(worst, ulps);
  }
  EXPECT_LE(worst, 2);
  EXPECT_EQ(exp_f(0.0f), 1.0f);
  EXPECT_TRUE(std::isnan(exp_f(NAN)));
  EXPECT_EQ(exp_f(-200.0f), 0.0f);      // libm fallback
  EXPECT_TRUE(std::isinf(exp_f(200.0f)));
}

TEST(FastMath, SinTurnsWithinTwoUlpOfDoubleAndCloseToSinCos) {
  int worst = 0;
  float worst_vs_sin_cos = 0.0f;
  for (int i = -300000; i <= 300000; ++i) {
    const float t = static_cast<float>(i) * 1e-5f;  // phases in [-3, 3]
    const float s = sin_turns(t);
    const double ref = std::sin(6.283185307179586 * static_cast<double>(t));
    if (std::fabs(ref) > 1e-3) {
      const float rf = static_cast<float>(ref);
      worst = std::max(worst, std::abs(static_cast<int>(bits_of(s)) - static_cast<int>(bits_of(rf))));
    }
    float sc, cc;
    sin_cos(6.28318530717958647692f * t, sc, cc);
    worst_vs_sin_cos = std::max(worst_vs_sin_cos, std::fabs(s - sc));
  }
  EXPECT_LE(worst, 2);
  // sin_cos(2 pi t) carries the rounding of 2 pi t (half an ulp of up to 18.8 here).
  EXPECT_LT(worst_vs_sin_cos, 2e-6f);
  EXPECT_EQ(sin_turns(0.0f), 0.0f);
  EXPECT_EQ(sin_turns(0.25f), 1.0f);
  EXPECT_EQ(sin_turns(0.75f), -1.0f);
  EXPECT_TRUE(std::isnan(sin_turns(NAN)));
}

}  // namespace
}  // namespace quadfx::fw
