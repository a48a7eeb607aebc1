#include "quadfx/fw/kinematics.hpp"

#include <cmath>

#include "quadfx/fw/fastmath.hpp"

namespace quadfx::fw {

namespace {

constexpr float kPi = 3.14159265358979323846f;

float wrap_pi(float a) noexcept {
  while (a > kPi) a -= 2.0f * kPi;
  while (a < -kPi) a += 2.0f * kPi;
  return a;
}


}  // namespace

const char* ik_status_name(IkStatus status) noexcept {
  switch (status) {
    case IkStatus::Ok: return "ok";
    case IkStatus::TooCloseToHipAxis: return "too close to the hip axis";
    case IkStatus::OutOfReach: return "out of reach";
    case IkStatus::OutsideJointLimits: return "outside the joint limits";
  }
  return "?";
}

Vec3 LegKinematics::hip_position(int leg) const noexcept {
  return Vec3(leg_front(leg) * robot_->hip_offset_x_m, leg_side(leg) * robot_->hip_offset_y_m,
              0.0f);
}

namespace {
LegTrig leg_trig(const LegAngles& q) noexcept {
  LegTrig t;
  sin_cos(q.thigh_rad, t.s1, t.c1);
  sin_cos(q.thigh_rad + q.calf_rad, t.s12, t.c12);
  sin_cos(q.hip_rad, t.s0, t.c0);
  return t;
}
}  // namespace

Vec3 LegKinematics::foot_position(int leg, const LegAngles& q) const noexcept {
  return foot_position(leg, leg_trig(q));
}

Vec3 LegKinematics::foot_position(int leg, const LegTrig& t) const noexcept {
  const float l0 = leg_side(leg) * robot_->thigh_offset_y_m;
  const float l1 = robot_->thigh_length_m;
  const float l2 = robot_->calf_length_m;
  const float xs = -l1 * t.s1 - l2 * t.s12;
  const float zs = -l1 * t.c1 - l2 * t.c12;
  return hip_position(leg) + Vec3(xs, l0 * t.c0 - zs * t.s0, l0 * t.s0 + zs * t.c0);
}

Mat3 LegKinematics::jacobian(int leg, const LegAngles& q) const noexcept {
  return jacobian(leg, leg_trig(q));
}

Mat3 LegKinematics::jacobian(int leg, const LegTrig& t) const noexcept {
  const float l0 = leg_side(leg) * robot_->thigh_offset_y_m;
  const float l1 = robot_->thigh_length_m;
  const float l2 = robot_->calf_length_m;
  const float s1 = t.s1, c1 = t.c1, s12 = t.s12, c12 = t.c12, s0 = t.s0, c0 = t.c0;
  const float zs = -l1 * c1 - l2 * c12;
  // d(xs, zs)/dq1 and /dq2
  const float dxs1 = -l1 * c1 - l2 * c12, dxs2 = -l2 * c12;
  const float dzs1 = l1 * s1 + l2 * s12, dzs2 = l2 * s12;
  Mat3 J;
  // column 0: hip abduction
  J(0, 0) = 0.0f;
  J(1, 0) = -l0 * s0 - zs * c0;
  J(2, 0) = l0 * c0 - zs * s0;
  // column 1: thigh
  J(0, 1) = dxs1;
  J(1, 1) = -dzs1 * s0;
  J(2, 1) = dzs1 * c0;
  // column 2: calf
  J(0, 2) = dxs2;
  J(1, 2) = -dzs2 * s0;
  J(2, 2) = dzs2 * c0;
  return J;
}

void LegKinematics::foot_and_jacobian(int leg, const LegAngles& q, Vec3& p, Mat3& J,
                                      float* c0_out, float* s0_out) const noexcept {
  // One set of sin/cos for both (bit-identical to foot_position() and jacobian()).
  const LegTrig t = leg_trig(q);
  p = foot_position(leg, t);
  J = jacobian(leg, t);
  if (c0_out != nullptr) *c0_out = t.c0;
  if (s0_out != nullptr) *s0_out = t.s0;
}

IkStatus LegKinematics::inverse(int leg, const Vec3& foot_base_m, LegAngles& q) const noexcept {
  return solve(leg, foot_base_m, q, nullptr);
}

IkStatus LegKinematics::solve(int leg, const Vec3& foot_base_m, LegAngles& q,
                              LegTrig* trig) const noexcept {
  const float l0 = robot_->thigh_offset_y_m;
  const float side = leg_side(leg);
  const float l1 = robot_->thigh_length_m;
  const float l2 = robot_->calf_length_m;
  const Vec3 p = foot_base_m - hip_position(leg);
  if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) {
    return IkStatus::OutOfReach;
  }
  const float r2_yz = p.y() * p.y() + p.z() * p.z();
  if (r2_yz < l0 * l0 * (1.0f + 1e-6f)) return IkStatus::TooCloseToHipAxis;
  // In the rotated hip frame the foot sits at (side*l0, zs) with zs < 0 (below the thigh axis).
  const float zs = -std::sqrt(r2_yz - l0 * l0);
  // q0 = wrap_pi(atan2(p_z, p_y) - atan2(zs, side l0)) with one atan2: the angle from
  // v = (side l0, zs) to u = (p_y, p_z) is atan2(v x u, v . u), already in (-pi, pi].
  const float v0y = side * l0;
  const float q0 = atan2_f(v0y * p.z() - zs * p.y(), v0y * p.y() + zs * p.z());
  const float xs = p.x();
  const float d2 = xs * xs + zs * zs;
  const float reach = l1 + l2;
  const float inner = std::fabs(l1 - l2);
  if (d2 > reach * reach || d2 < inner * inner || d2 < 1e-12f) return IkStatus::OutOfReach;
  const float cos_knee = clampf((d2 - l1 * l1 - l2 * l2) / (2.0f * l1 * l2), -1.0f, 1.0f);
  const float q2 = -acos_f(cos_knee);
  // Foot direction measured from straight down, positive towards -x.
  // q1 = alpha - beta, alpha = atan2(-xs, -zs), beta = atan2(l2 sin q2, l1 + l2 cos q2),
  // as one atan2 of the angle from (l1 + l2 cos q2, l2 sin q2) to (-zs, -xs).
  // cos q2 = cos_knee, sin q2 = -sqrt(1 - cos_knee^2) (q2 = -acos in [-pi, 0]).
  const float c2 = cos_knee;
  // max(0, 1 - c2^2) as a compare (std::fmax is a call into newlib on the targets); the same
  // value, as c2 is finite here.
  const float sin2_knee = 1.0f - cos_knee * cos_knee;
  const float s2 = -std::sqrt(sin2_knee > 0.0f ? sin2_knee : 0.0f);
  const float bx = l1 + l2 * c2, by = l2 * s2;
  const float q1 = atan2_f(bx * -xs - by * -zs, bx * -zs + by * -xs);
  q.hip_rad = q0;
  q.thigh_rad = wrap_pi(q1);
  q.calf_rad = q2;
  if (trig != nullptr) {
    // |(side l0, zs)| = |(p_y, p_z)| = sqrt(r2_yz); the knee triangle's sides as above.
    const float inv0 = 1.0f / r2_yz;
    trig->c0 = (v0y * p.y() + zs * p.z()) * inv0;
    trig->s0 = (v0y * p.z() - zs * p.y()) * inv0;
    const float inv1 = 1.0f / std::sqrt((bx * bx + by * by) * d2);
    const float c1 = (bx * -zs + by * -xs) * inv1;
    const float s1 = (bx * -xs - by * -zs) * inv1;
    trig->c1 = c1;
    trig->s1 = s1;
    trig->s12 = s1 * c2 + c1 * s2;
    trig->c12 = c1 * c2 - s1 * s2;
  }
  const auto& lim = robot_->limits;
  const bool inside = q.hip_rad >= lim[0].q_min_rad && q.hip_rad <= lim[0].q_max_rad &&
                      q.thigh_rad >= lim[1].q_min_rad && q.thigh_rad <= lim[1].q_max_rad &&
                      q.calf_rad >= lim[2].q_min_rad && q.calf_rad <= lim[2].q_max_rad;
  return inside ? IkStatus::Ok : IkStatus::OutsideJointLimits;
}

IkStatus LegKinematics::inverse_clamped(int leg, const Vec3& foot_base_m, LegAngles& q,
                                        LegTrig& trig, float max_reach_fraction) const noexcept {
  LegAngles sol = q;
  const IkStatus st = solve(leg, foot_base_m, sol, &trig);
  if (st == IkStatus::Ok) {
    q = sol;  // inside the limits: inverse_clamped() would return the same angles
    return st;
  }
  const IkStatus first = inverse_clamped(leg, foot_base_m, q, max_reach_fraction);
  sin_cos(q.thigh_rad, trig.s1, trig.c1);
  sin_cos(q.thigh_rad + q.calf_rad, trig.s12, trig.c12);
  sin_cos(q.hip_rad, trig.s0, trig.c0);
  return first;
}

IkStatus LegKinematics::inverse_clamped(int leg, const Vec3& foot_base_m, LegAngles& q,
                                        float max_reach_fraction) const noexcept {
  LegAngles sol = q;
  const IkStatus first = inverse(leg, foot_base_m, sol);
  if (first == IkStatus::TooCloseToHipAxis || first == IkStatus::OutOfReach) {
    // Pull the target back along the ray from the thigh joint (at default abduction) to it.
    const float l0 = robot_->thigh_offset_y_m;
    const float reach = max_reach_fraction * (robot_->thigh_length_m + robot_->calf_length_m);
    const Vec3 hip = hip_position(leg);
    Vec3 p = foot_base_m - hip;
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) {
      p = Vec3(0.0f, 0.0f, -reach);
    }
    // Keep the foot outside the hip-axis cylinder and below it.
    const float side = leg_side(leg);
    Vec3 thigh_joint(0.0f, side * l0, 0.0f);
    Vec3 d = p - thigh_joint;
    float n = d.norm();
    if (n < 1e-6f) {
      d = Vec3(0.0f, 0.0f, -1.0f);
      n = 1.0f;
    }
    if (n > reach) d *= reach / n;
    if (n < 0.05f) d *= 0.05f / n;
    Vec3 target = hip + thigh_joint + d;
    (void)inverse(leg, target, sol);
  }
  const auto& lim = robot_->limits;
  if (!std::isfinite(sol.hip_rad)) sol.hip_rad = 0.0f;
  if (!std::isfinite(sol.thigh_rad)) sol.thigh_rad = 0.0f;
  if (!std::isfinite(sol.calf_rad)) sol.calf_rad = lim[2].q_max_rad;
  q.hip_rad = clampf(sol.hip_rad, lim[0].q_min_rad, lim[0].q_max_rad);
  q.thigh_rad = clampf(sol.thigh_rad, lim[1].q_min_rad, lim[1].q_max_rad);
  q.calf_rad = clampf(sol.calf_rad, lim[2].q_min_rad, lim[2].q_max_rad);
  return first;
}

LegAngles LegKinematics::leg_angles(const JointVec& q, int leg) noexcept {
  const auto b = static_cast<unsigned>(joint_index(leg, 0));
  return LegAngles{q[b], q[b + 1], q[b + 2]};
}

void LegKinematics::set_leg_angles(JointVec& q, int leg, const LegAngles& a) noexcept {
  const auto b = static_cast<unsigned>(joint_index(leg, 0));
  q[b] = a.hip_rad;
  q[b + 1] = a.thigh_rad;
  q[b + 2] = a.calf_rad;
}

}  // namespace quadfx::fw
