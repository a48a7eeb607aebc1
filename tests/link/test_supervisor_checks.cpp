// The supervisor's sensor check and actuation clamp (host build of firmware/app): the default
// pose is accepted, and the single-pass check and clamp equal a field-by-field reference on
// random and edge-case inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "quadfx/app/safety.hpp"
#include "quadfx/fw/robot.hpp"

namespace fw = quadfx::fw;
namespace app = quadfx::app;

namespace {

fw::Sensors standing() {
  fw::Sensors s;
  s.q_rad = fw::kGo1.default_q_rad;
  return s;
}

}  // namespace

TEST(Supervisor, AcceptsTheDefaultPose) {
  app::Supervisor sup(fw::kGo1);
  EXPECT_EQ(sup.check_sensors(standing()), app::SensorCheck::Ok);
  fw::Sensors tilted = standing();
  tilted.projected_gravity = {0.6f, 0.0f, -0.8f};  // 37 degrees of pitch: still plausible
  EXPECT_EQ(sup.check_sensors(tilted), app::SensorCheck::Ok);
}

// ---- the supervisor's single-pass checks against the same checks written plainly:
// every value finite first, then the ranges; the actuation's finiteness before any clamp.
namespace {

app::SensorCheck reference_check_sensors(const fw::Sensors& s, const app::SafetyConfig& cfg) {
  auto finite = [](const auto& v) {
    for (float x : v)
      if (!std::isfinite(x)) return false;
    return true;
  };
  if (!finite(s.projected_gravity) || !finite(s.omega_body_rad_s) || !finite(s.q_rad) || !finite(s.qd_rad_s))
    return app::SensorCheck::NotFinite;
  const auto& g = s.projected_gravity;
  if (std::fabs(std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]) - 1.0f) > cfg.gravity_norm_tolerance)
    return app::SensorCheck::OutOfRange;
  for (float w : s.omega_body_rad_s)
    if (std::fabs(w) > cfg.omega_max_rad_s) return app::SensorCheck::OutOfRange;
  for (unsigned j = 0; j < 12; ++j) {
    const fw::JointLimits& lim = fw::kGo1.limits[j % 3];
    if (s.q_rad[j] < lim.q_min_rad - cfg.q_margin_rad || s.q_rad[j] > lim.q_max_rad + cfg.q_margin_rad)
      return app::SensorCheck::OutOfRange;
    if (std::fabs(s.qd_rad_s[j]) > cfg.qd_limit_factor * lim.qd_max_rad_s) return app::SensorCheck::OutOfRange;
  }
  return app::SensorCheck::Ok;
}

// One of: a typical value, NaN, +-inf, or something beyond the plausible ranges.
float perturbed(std::mt19937& rng, float typical, float beyond) {
  switch (rng() % 40) {
    case 0: return std::numeric_limits<float>::quiet_NaN();
    case 1: return std::numeric_limits<float>::infinity();
    case 2: return -std::numeric_limits<float>::infinity();
    case 3: return beyond;
    case 4: return -beyond;
    default: return typical;
  }
}

}  // namespace

TEST(Supervisor, SinglePassSensorCheckEqualsCheckInOrder) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const app::Supervisor sup(fw::kGo1);
  int counts[3] = {0, 0, 0};
  for (int trial = 0; trial < 20000; ++trial) {
    fw::Sensors s = standing();
    const bool clean = trial % 4 == 0;  // a quarter untouched but jittered: mostly Ok
    for (auto& g : s.projected_gravity) g = clean ? g + 0.05f * u(rng) : perturbed(rng, g + 0.05f * u(rng), 3.0f);
    for (auto& w : s.omega_body_rad_s) w = clean ? 2.0f * u(rng) : perturbed(rng, 2.0f * u(rng), 40.0f);
    for (unsigned j = 0; j < 12; ++j) {
      s.q_rad[j] = clean ? s.q_rad[j] + 0.3f * u(rng) : perturbed(rng, s.q_rad[j] + 0.3f * u(rng), 9.0f);
      s.qd_rad_s[j] = clean ? 5.0f * u(rng) : perturbed(rng, 5.0f * u(rng), 500.0f);
    }
    const app::SensorCheck got = sup.check_sensors(s);
    ASSERT_EQ(got, reference_check_sensors(s, sup.config())) << "trial " << trial;
    ++counts[static_cast<int>(got)];
  }
  EXPECT_GT(counts[0], 1000);  // every outcome exercised
  EXPECT_GT(counts[1], 1000);
  EXPECT_GT(counts[2], 500);
}

TEST(Supervisor, ClampActuationCatchesEveryNonFiniteFieldAsBefore) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const app::Supervisor sup(fw::kGo1);
  for (int trial = 0; trial < 5000; ++trial) {
    const fw::Sensors s = standing();
    fw::Actuation a;
    for (unsigned j = 0; j < 12; ++j) {
      a.q_des_rad[j] = s.q_rad[j] + 0.5f * u(rng);
      a.qd_des_rad_s[j] = 3.0f * u(rng);
      a.kp_nm_rad[j] = 40.0f + 80.0f * u(rng);
      a.kd_nm_s_rad[j] = 1.5f + 10.0f * u(rng);
      a.tau_ff_nm[j] = 30.0f * u(rng);
    }
    // None, one or two non-finite fields, anywhere (also in the last joint's last field).
    const int bad = trial % 3;
    for (int b = 0; b < bad; ++b) {
      fw::JointVec* fields[] = {&a.q_des_rad, &a.qd_des_rad_s, &a.kp_nm_rad, &a.kd_nm_s_rad, &a.tau_ff_nm};
      const float v = (rng() % 3 == 0) ? std::numeric_limits<float>::quiet_NaN()
                                       : ((rng() % 2) ? 1.0f : -1.0f) * std::numeric_limits<float>::infinity();
      (*fields[rng() % 5])[rng() % 12] = v;
    }
    fw::Actuation got = a;
    const app::ClampCounts n = sup.clamp_actuation(s, got);
    if (bad > 0) {
      fw::Actuation damped;
      sup.damping_actuation(s.q_rad, damped);
      EXPECT_EQ(n.replaced, 1u);
      EXPECT_EQ(n.clamped, 0u);
      EXPECT_EQ(n.position, 0u);
      for (unsigned j = 0; j < 12; ++j) {
        ASSERT_EQ(got.q_des_rad[j], damped.q_des_rad[j]);
        ASSERT_EQ(got.kp_nm_rad[j], 0.0f);
        ASSERT_EQ(got.kd_nm_s_rad[j], damped.kd_nm_s_rad[j]);
        ASSERT_EQ(got.qd_des_rad_s[j], 0.0f);
        ASSERT_EQ(got.tau_ff_nm[j], 0.0f);
      }
    } else {
      EXPECT_EQ(n.replaced, 0u);
      for (unsigned j = 0; j < 12; ++j) {
        const fw::JointLimits& lim = fw::kGo1.limits[j % 3];
        ASSERT_GE(got.kp_nm_rad[j], 0.0f);
        ASSERT_LE(got.kp_nm_rad[j], sup.config().kp_max_nm_rad);
        ASSERT_GE(got.q_des_rad[j], lim.q_min_rad);
        ASSERT_LE(got.q_des_rad[j], lim.q_max_rad);
        ASSERT_LE(std::fabs(got.tau_ff_nm[j]), lim.tau_max_nm);
      }
    }
  }
}
