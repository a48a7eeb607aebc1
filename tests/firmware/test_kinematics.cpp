#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <random>

#include <cstdint>
#include <cstring>

#include "quadfx/fw/fastmath.hpp"
#include "quadfx/fw/kinematics.hpp"

namespace quadfx::fw {
namespace {

class KinematicsTest : public ::testing::Test {
 protected:
  LegKinematics kin{kGo1};
};

TEST_F(KinematicsTest, ZeroAnglesHangStraightDown) {
  for (int leg = 0; leg < kNumLegs; ++leg) {
    const Vec3 p = kin.foot_position(leg, LegAngles{0.0f, 0.0f, 0.0f});
    EXPECT_NEAR(p.x(), leg_front(leg) * kGo1.hip_offset_x_m, 1e-6f);
    EXPECT_NEAR(p.y(), leg_side(leg) * (kGo1.hip_offset_y_m + kGo1.thigh_offset_y_m), 1e-6f);
    EXPECT_NEAR(p.z(), -(kGo1.thigh_length_m + kGo1.calf_length_m), 1e-6f);
  }
}

TEST_F(KinematicsTest, PositiveThighSwingsFootBackwardsAndHipAbductsAboutX) {
  const Vec3 p0 = kin.foot_position(0, LegAngles{0.0f, 0.0f, 0.0f});
  const Vec3 p1 = kin.foot_position(0, LegAngles{0.0f, 0.3f, 0.0f});
  EXPECT_LT(p1.x(), p0.x() - 0.1f);
  // A positive abduction (rotation about +x) takes a hanging foot (-z) towards +y.
  const Vec3 p2 = kin.foot_position(0, LegAngles{0.2f, 0.0f, 0.0f});
  EXPECT_GT(p2.y(), p0.y() + 0.05f);
}

TEST_F(KinematicsTest, DefaultPoseStandsNearNominalHeight) {
  for (int leg = 0; leg < kNumLegs; ++leg) {
    const Vec3 p = kin.foot_position(leg, LegKinematics::leg_angles(kGo1.default_q_rad, leg));
    const float base_height = -p.z() + kGo1.foot_radius_m;
    EXPECT_GT(base_height, 0.28f);
    EXPECT_LT(base_height, 0.34f);
  }
}

TEST_F(KinematicsTest, FkOfIkIsIdentityOverTheWorkspace) {
  int solved = 0;
  for (int leg = 0; leg < kNumLegs; ++leg) {
    for (float q0 = -0.7f; q0 <= 0.7f; q0 += 0.1f) {
      for (float q1 = -0.9f; q1 <= 2.2f; q1 += 0.1f) {
        for (float q2 = -2.6f; q2 <= -0.95f; q2 += 0.1f) {
          const LegAngles q{q0, q1, q2};
          // The IK's branch: foot below the thigh axis (z_s < 0), as in any standing pose.
          const float zs = -kGo1.thigh_length_m * std::cos(q1) -
                           kGo1.calf_length_m * std::cos(q1 + q2);
          if (zs > -0.03f) continue;
          const Vec3 p = kin.foot_position(leg, q);
          LegAngles sol{};
          const IkStatus st = kin.inverse(leg, p, sol);
          ASSERT_EQ(st, IkStatus::Ok) << "leg " << leg << " q " << q0 << " " << q1 << " " << q2;
          // The knee-backwards branch is unique: angles come back too.
          EXPECT_NEAR(sol.hip_rad, q0, 2e-3f);
          EXPECT_NEAR(sol.thigh_rad, q1, 2e-3f);
          EXPECT_NEAR(sol.calf_rad, q2, 2e-3f);
          const Vec3 p2 = kin.foot_position(leg, sol);
          EXPECT_LT((p2 - p).norm(), 1e-5f);
          ++solved;
        }
      }
    }
  }
  EXPECT_GT(solved, 3000);
}

TEST_F(KinematicsTest, IkRefusesUnreachablePointsCleanly) {
  const LegAngles sentinel{0.123f, 0.456f, -1.789f};
  const Vec3 hip = kin.hip_position(0);
  struct Case {
    Vec3 p;
    IkStatus expect;
  };
  const Case cases[] = {
      {hip + Vec3(0.0f, 0.08f, -0.5f), IkStatus::OutOfReach},         // too far below
      {hip + Vec3(0.40f, 0.08f, -0.2f), IkStatus::OutOfReach},        // too far forward
      {hip + Vec3(0.0f, 0.01f, 0.01f), IkStatus::TooCloseToHipAxis},  // inside the hip cylinder
      {hip, IkStatus::TooCloseToHipAxis},
      {Vec3(NAN, 0.0f, -0.3f), IkStatus::OutOfReach},
      {Vec3(INFINITY, 0.0f, -0.3f), IkStatus::OutOfReach},
  };
  for (const Case& c : cases) {
    LegAngles q = sentinel;
    EXPECT_EQ(kin.inverse(0, c.p, q), c.expect);
    EXPECT_EQ(q.hip_rad, sentinel.hip_rad);
    EXPECT_EQ(q.thigh_rad, sentinel.thigh_rad);
    EXPECT_EQ(q.calf_rad, sentinel.calf_rad);
    // The clamped variant reports the same status and still gives finite, in-limit angles.
    LegAngles qc = sentinel;
    EXPECT_EQ(kin.inverse_clamped(0, c.p, qc), c.expect);
    EXPECT_TRUE(std::isfinite(qc.hip_rad) && std::isfinite(qc.thigh_rad) &&
                std::isfinite(qc.calf_rad));
    EXPECT_GE(qc.calf_rad, kGo1.limits[2].q_min_rad);
    EXPECT_LE(qc.calf_rad, kGo1.limits[2].q_max_rad);
  }
}

TEST_F(KinematicsTest, IkFlagsSolutionsOutsideTheJointLimits) {
  // Nearly straight knee (calf -0.3 rad) is reachable but beyond the calf limit -0.916.
  const Vec3 p = kin.foot_position(1, LegAngles{0.0f, 0.2f, -0.3f});
  LegAngles q{};
  EXPECT_EQ(kin.inverse(1, p, q), IkStatus::OutsideJointLimits);
  EXPECT_NEAR(q.calf_rad, -0.3f, 1e-3f);
  LegAngles qc{};
  kin.inverse_clamped(1, p, qc);
  EXPECT_FLOAT_EQ(qc.calf_rad, kGo1.limits[2].q_max_rad);
}

TEST_F(KinematicsTest, JacobianMatchesFiniteDifferences) {
  const float h = 1e-3f;
  for (int leg = 0; leg < kNumLegs; ++leg) {
    for (const LegAngles& q : {LegAngles{0.1f, 0.8f, -1.5f}, LegAngles{-0.5f, 1.9f, -2.3f},
                               LegAngles{0.6f, -0.5f, -1.0f}}) {
      const Mat3 J = kin.jacobian(leg, q);
      for (int j = 0; j < 3; ++j) {
        LegAngles qp = q, qm = q;
        float* fp = j == 0 ? &qp.hip_rad : (j == 1 ? &qp.thigh_rad : &qp.calf_rad);
        float* fm = j == 0 ? &qm.hip_rad : (j == 1 ? &qm.thigh_rad : &qm.calf_rad);
        *fp += h;
        *fm -= h;
        const Vec3 d = (kin.foot_position(leg, qp) - kin.foot_position(leg, qm)) / (2.0f * h);
        for (int r = 0; r < 3; ++r) {
          EXPECT_NEAR(J(r, j), d(r), 2e-3f) << "leg " << leg << " row " << r << " col " << j;
        }
      }
    }
  }
}

// The core's sin_cos (one range reduction for both) stays within 1 ulp of libm where it is used
// (joint angles, phases: |x| < 200) and gives NaN for NaN / inf like std::sin.
TEST(FastMath, SinCosWithinOneUlpOfLibm) {
  auto ulps = [](float a, float b) {
    std::int32_t ia = 0, ib = 0;
    std::memcpy(&ia, &a, sizeof ia);
    std::memcpy(&ib, &b, sizeof ib);
    return ia > ib ? ia - ib : ib - ia;
  };
  int worst = 0;
  double worst_abs = 0.0;
  for (float x = -20.0f; x < 20.0f; x += 3.7e-4f) {
    float s = 0.0f, c = 0.0f;
    sin_cos(x, s, c);
    const float rs = std::sin(x), rc = std::cos(x);
    worst_abs = std::fmax(worst_abs, std::fmax(std::fabs(s - rs), std::fabs(c - rc)));
    if (std::fabs(rs) > 1e-3f && (s < 0.0f) == (rs < 0.0f)) worst = std::max(worst, ulps(s, rs));
    if (std::fabs(rc) > 1e-3f && (c < 0.0f) == (rc < 0.0f)) worst = std::max(worst, ulps(c, rc));
  }
  EXPECT_LE(worst, 1);
  EXPECT_LE(worst_abs, 1.2e-7);
  float s = 0.0f, c = 0.0f;
  sin_cos(std::nanf(""), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
  sin_cos(INFINITY, s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
  sin_cos(1000.0f, s, c);  // falls back to libm
  EXPECT_EQ(s, std::sin(1000.0f));
  EXPECT_EQ(c, std::cos(1000.0f));
}

// Error of a float result in units of the float ulp at the exact (double) value.
double ulp_error(float f, double exact) {
  const double a = std::fabs(exact);
  int e = 0;
  std::frexp(a, &e);
  const double ulp = a < FLT_MIN ? std::ldexp(1.0, -149) : std::ldexp(1.0, e - 24);
  return std::fabs(static_cast<double>(f) - exact) / ulp;
}

// atan2_f against the double atan2 of the same float inputs: every direction on circles of
// radius 1, 1e-30 (subnormal parts) and 3e38 (near overflow), random pairs over all
// exponents, ratios around the reduction's switch (1/2) and the octant edges (1), zeros,
// infinities and NaN. Within 2 ulp (libm's atan2f here: ~1.5).
TEST(FastMath, Atan2WithinTwoUlp) {
  double worst = 0.0;
  float wy = 0.0f, wx = 0.0f;
  auto check = [&](float y, float x) {
    const double e = ulp_error(atan2_f(y, x), std::atan2(static_cast<double>(y), static_cast<double>(x)));
    if (e > worst) {
      worst = e;
      wy = y;
      wx = x;
    }
  };
  constexpr int kDirections = 400000;
  for (int i = 0; i < kDirections; ++i) {
    const double a = -M_PI + 2.0 * M_PI * i / kDirections;
    for (double radius : {1.0, 1e-30, 3e38}) {
      check(static_cast<float>(radius * std::sin(a)), static_cast<float>(radius * std::cos(a)));
    }
  }
  std::mt19937 gen(5);
  std::uniform_real_distribution<float> mant(-1.0f, 1.0f);
  std::uniform_int_distribution<int> expo(-149, 127);
  for (int i = 0; i < 400000; ++i) {
    check(std::ldexp(mant(gen), expo(gen)), std::ldexp(mant(gen), expo(gen)));
    check(mant(gen), mant(gen));
  }
  for (float ratio : {0.5f, 1.0f}) {
    float y = ratio;
    for (int i = 0; i < 20000; ++i) y = std::nextafter(y, 0.0f);
    for (int i = 0; i < 40000; ++i, y = std::nextafter(y, 2.0f)) {
      check(y, 1.0f);
      check(1.0f, -y);
      check(-y, -1.0f);
      check(-1.0f, y);
    }
  }
  EXPECT_LE(worst, 2.0) << "at y " << wy << " x " << wx;
  // Signed zeros and exact values as atan2.
  EXPECT_EQ(atan2_f(0.0f, 1.0f), 0.0f);
  EXPECT_FALSE(std::signbit(atan2_f(0.0f, 0.0f)));
  EXPECT_TRUE(std::signbit(atan2_f(-0.0f, 0.0f)));
  EXPECT_EQ(atan2_f(0.0f, -0.0f), std::atan2(0.0f, -0.0f));    // pi
  EXPECT_EQ(atan2_f(-0.0f, -0.0f), std::atan2(-0.0f, -0.0f));  // -pi
  EXPECT_EQ(atan2_f(0.0f, -1.0f), std::atan2(0.0f, -1.0f));
  EXPECT_EQ(atan2_f(1.0f, 0.0f), std::atan2(1.0f, 0.0f));      // pi/2
  EXPECT_EQ(atan2_f(-1e-40f, 0.0f), std::atan2(-1e-40f, 0.0f));
  EXPECT_EQ(atan2_f(1.0f, 1.0f), std::atan2(1.0f, 1.0f));      // pi/4
  EXPECT_EQ(atan2_f(FLT_MAX, FLT_MAX), std::atan2(FLT_MAX, FLT_MAX));
  EXPECT_EQ(atan2_f(FLT_MAX, -FLT_MAX), std::atan2(FLT_MAX, -FLT_MAX));
  EXPECT_EQ(atan2_f(1e-45f, 1e-45f), std::atan2(1e-45f, 1e-45f));
  EXPECT_EQ(atan2_f(INFINITY, -INFINITY), std::atan2(INFINITY, -INFINITY));  // libm fallback
  EXPECT_EQ(atan2_f(1.0f, INFINITY), 0.0f);
  EXPECT_TRUE(std::isnan(atan2_f(NAN, 1.0f)));
  EXPECT_TRUE(std::isnan(atan2_f(1.0f, NAN)));
  EXPECT_TRUE(std::isnan(atan2_f(NAN, NAN)));
}

// acos_f against the double acos: a dense grid over [-1, 1], every float near +-1 and +-1/2
// (the reduction's switch), powers of two down to the subnormals, and outside the domain.
// Within 2 ulp (libm's acosf here: ~0.9).
TEST(FastMath, AcosWithinTwoUlp) {
  double worst = 0.0;
  float wx = 0.0f;
  auto check = [&](float x) {
    const double e = ulp_error(acos_f(x), std::acos(static_cast<double>(x)));
    if (e > worst) {
      worst = e;
      wx = x;
    }
  };
  constexpr int kGrid = 2000000;
  for (int i = 0; i <= kGrid; ++i) check(-1.0f + 2.0f * static_cast<float>(i) / kGrid);
  float x = 1.0f;
  for (int i = 0; i < 200000; ++i, x = std::nextafter(x, 0.0f)) {
    check(x);
    check(-x);
  }
  x = 0.5f;
  for (int i = 0; i < 20000; ++i) x = std::nextafter(x, 0.0f);
  for (int i = 0; i < 40000; ++i, x = std::nextafter(x, 1.0f)) {
    check(x);
    check(-x);
  }
  for (int k = 0; k <= 149; ++k) {
    check(std::ldexp(1.0f, -k));
    check(-std::ldexp(1.0f, -k));
  }
  EXPECT_LE(worst, 2.0) << "at x " << wx;
  EXPECT_EQ(acos_f(1.0f), 0.0f);
  EXPECT_EQ(acos_f(-1.0f), std::acos(-1.0f));  // pi as a float
  EXPECT_EQ(acos_f(0.0f), std::acos(0.0f));    // pi/2 as a float
  EXPECT_EQ(acos_f(-0.0f), std::acos(0.0f));
  EXPECT_TRUE(std::isnan(acos_f(1.0000001f)));
  EXPECT_TRUE(std::isnan(acos_f(-2.0f)));
  EXPECT_TRUE(std::isnan(acos_f(1e30f)));
  EXPECT_TRUE(std::isnan(acos_f(INFINITY)));
  EXPECT_TRUE(std::isnan(acos_f(NAN)));
}

// inverse_clamped() with LegTrig: the same angles as without, and sin/cos (hence the Jacobian)
// equal to those of the angles within float rounding, over the workspace and beyond it.
TEST_F(KinematicsTest, IkTrigMatchesTheAnglesAndJacobian) {
  float worst = 0.0f;
  for (int leg = 0; leg < kNumLegs; ++leg) {
    for (float x = -0.3f; x <= 0.3f; x += 0.02f) {
      for (float y = -0.1f; y <= 0.1f; y += 0.02f) {
        for (float z = -0.45f; z <= -0.05f; z += 0.02f) {
          const Vec3 t = kin.hip_position(leg) + Vec3(x, leg_side(leg) * kGo1.thigh_offset_y_m + y, z);
          LegAngles a = LegKinematics::leg_angles(kGo1.default_q_rad, leg);
          LegAngles b = a;
          LegTrig trig;
          EXPECT_EQ(kin.inverse_clamped(leg, t, a, trig), kin.inverse_clamped(leg, t, b));
          ASSERT_EQ(a.hip_rad, b.hip_rad);
          ASSERT_EQ(a.thigh_rad, b.thigh_rad);
          ASSERT_EQ(a.calf_rad, b.calf_rad);
          const Mat3 dJ = kin.jacobian(leg, trig) - kin.jacobian(leg, a);
          worst = std::fmax(worst, dJ.cwiseAbs().maxCoeff());
        }
      }
    }
  }
  EXPECT_LE(worst, 5e-7f);
}

// foot_and_jacobian() is foot_position() and jacobian() in one (same bits).
TEST_F(KinematicsTest, FootAndJacobianTogetherAreTheSame) {
  for (int leg = 0; leg < kNumLegs; ++leg) {
    for (float q1 = -0.5f; q1 < 2.0f; q1 += 0.3f) {
      const LegAngles q{0.2f * leg_side(leg), q1, -1.4f};
      Vec3 p;
      Mat3 J;
      float c0 = 0.0f, s0 = 0.0f;
      kin.foot_and_jacobian(leg, q, p, J, &c0, &s0);
      EXPECT_EQ(p, kin.foot_position(leg, q));
      EXPECT_EQ(J, kin.jacobian(leg, q));
      float rs = 0.0f, rc = 0.0f;
      sin_cos(q.hip_rad, rs, rc);
      EXPECT_EQ(c0, rc);
      EXPECT_EQ(s0, rs);
    }
  }
}

}  // namespace
}  // namespace quadfx::fw
