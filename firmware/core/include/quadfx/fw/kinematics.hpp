// Analytic 3-DoF leg kinematics of the robot description.
//
// Leg chain (base frame: x forward, y left, z up), for leg i with side s = leg_side(i) and
// front sign f = leg_front(i):
//   hip joint at   h = (f * hip_offset_x, s * hip_offset_y, 0), abduction q0 about +x
//   thigh joint at h + Rx(q0) (0, s * l0, 0), q1 about +y        (l0 = thigh_offset_y)
//   knee at        thigh joint + Rx(q0) Ry(q1) (0, 0, -l1),  q2 about +y (relative)
//   foot centre at knee + Rx(q0) Ry(q1 + q2) (0, 0, -l2)
// Written out, with the sagittal coordinates
//   x_s = -l1 sin q1 - l2 sin(q1 + q2),   z_s = -l1 cos q1 - l2 cos(q1 + q2)
//   p = h + (x_s,  s l0 cos q0 - z_s sin q0,  s l0 sin q0 + z_s cos q0).
// IK is the knee-backwards branch (q2 < 0) with the foot below the thigh axis (z_s < 0), the one
// every standing pose uses. It refuses points the leg
// cannot reach (status, never NaN): closer to the hip's x axis than l0 in the y-z plane, or
// outside the annulus |l1 - l2| .. l1 + l2 in the sagittal plane, or whose solution lies outside
// the joint limits (then q is still written, for diagnosis, but the status says so).
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "quadfx/fw/types.hpp"

namespace quadfx::fw {

using Vec3 = Eigen::Matrix<float, 3, 1>;
using Mat3 = Eigen::Matrix<float, 3, 3>;

enum class IkStatus : std::uint8_t {
  Ok = 0,
  TooCloseToHipAxis = 1,  // |(y, z) - hip| < thigh offset: no hip angle puts the foot there
  OutOfReach = 2,         // sagittal distance beyond l1 + l2 (or inside |l1 - l2|)
  OutsideJointLimits = 3, // a solution exists but violates the joint limits (q written)
};

const char* ik_status_name(IkStatus status) noexcept;

struct LegAngles {
  float hip_rad = 0.0f;
  float thigh_rad = 0.0f;
  float calf_rad = 0.0f;
};

/// sin/cos of a leg's hip, thigh and thigh + calf angles (what the Jacobian needs).
struct LegTrig {
  float s0 = 0.0f, c0 = 1.0f;    // hip
  float s1 = 0.0f, c1 = 1.0f;    // thigh
  float s12 = 0.0f, c12 = 1.0f;  // thigh + calf
};

class LegKinematics {
 public:
  explicit LegKinematics(const RobotDescription& robot) noexcept : robot_(&robot) {}

  /// Hip joint position of a leg in the base frame.
  Vec3 hip_position(int leg) const noexcept;

  /// Foot centre in the base frame.
  Vec3 foot_position(int leg, const LegAngles& q) const noexcept;

  /// J = d foot_position / d (q0, q1, q2), base frame, columns per joint.
  Mat3 jacobian(int leg, const LegAngles& q) const noexcept;

  /// foot_position() and jacobian() together (the same values, one set of sin/cos); also
  /// cos/sin of the hip angle when asked for.
  void foot_and_jacobian(int leg, const LegAngles& q, Vec3& p, Mat3& J, float* c0 = nullptr,
                         float* s0 = nullptr) const noexcept;

  /// Foot centre in the base frame -> joint angles. On anything but Ok for the first two
  /// failure kinds, q is left untouched.
  IkStatus inverse(int leg, const Vec3& foot_base_m, LegAngles& q) const noexcept;

  /// Like inverse(), but first pulls an unreachable target back into the workspace (towards
  /// the thigh joint, to at most `max_reach_fraction` of l1 + l2) and clamps the result to the
  /// joint limits. Always writes a finite q; returns the status of the original target.
  IkStatus inverse_clamped(int leg, const Vec3& foot_base_m, LegAngles& q,
                           float max_reach_fraction = 0.98f) const noexcept;

  /// inverse_clamped() that also gives sin/cos of the result: from the IK geometry when the
  /// target was solved inside the limits (no trig calls; equal to sin/cos of q within float
  /// rounding), else from the clamped angles.
  IkStatus inverse_clamped(int leg, const Vec3& foot_base_m, LegAngles& q, LegTrig& trig,
                           float max_reach_fraction = 0.98f) const noexcept;

  /// jacobian() from precomputed sin/cos.
  Mat3 jacobian(int leg, const LegTrig& t) const noexcept;
  /// foot_position() from precomputed sin/cos.
  Vec3 foot_position(int leg, const LegTrig& t) const noexcept;

  /// Angles of leg `leg` out of a joint vector and back.
  static LegAngles leg_angles(const JointVec& q, int leg) noexcept;
  static void set_leg_angles(JointVec& q, int leg, const LegAngles& a) noexcept;

  const RobotDescription& robot() const noexcept { return *robot_; }

 private:
  IkStatus solve(int leg, const Vec3& foot_base_m, LegAngles& q, LegTrig* trig) const noexcept;
  const RobotDescription* robot_;
};

}  // namespace quadfx::fw
