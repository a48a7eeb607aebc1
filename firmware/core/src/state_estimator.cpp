#include "quadfx/fw/state_estimator.hpp"

#include <Eigen/Geometry>
#include <cmath>

namespace quadfx::fw {

Attitude attitude_from_gravity(const std::array<float, 3>& g) noexcept {
  const float n = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  if (!(n > 1e-6f) || !std::isfinite(n)) return Attitude{};
  const float gx = g[0] / n, gy = g[1] / n, gz = g[2] / n;
  Attitude a;
  a.pitch_rad = std::asin(gx < -1.0f ? -1.0f : (gx > 1.0f ? 1.0f : gx));
  a.roll_rad = std::atan2(-gy, -gz);
  return a;
}

Mat3 base_to_yaw_aligned(const Attitude& att) noexcept {
  const float cr = std::cos(att.roll_rad), sr = std::sin(att.roll_rad);
  const float cp = std::cos(att.pitch_rad), sp = std::sin(att.pitch_rad);
  Mat3 rx, ry;
  rx << 1.0f, 0.0f, 0.0f, 0.0f, cr, -sr, 0.0f, sr, cr;
  ry << cp, 0.0f, sp, 0.0f, 1.0f, 0.0f, -sp, 0.0f, cp;
  return ry * rx;
}

void StateEstimator::update(const Sensors& s, const LegVec& w, float dt_s) noexcept {
  est_.attitude = attitude_from_gravity(s.projected_gravity);
  const Vec3 omega(s.omega_body_rad_s[0], s.omega_body_rad_s[1], s.omega_body_rad_s[2]);
  Vec3 g_b(s.projected_gravity[0], s.projected_gravity[1], s.projected_gravity[2]);
  const float gn = g_b.norm();
  g_b = gn > 1e-6f && std::isfinite(gn) ? Vec3(g_b / gn) : Vec3(0.0f, 0.0f, -1.0f);
  const Vec3 r_foot_g = foot_radius_m_ * g_b;
  Vec3 sum = Vec3::Zero();
  float wsum = 0.0f;
  for (int leg = 0; leg < kNumLegs; ++leg) {
    const float wi = w[static_cast<unsigned>(leg)];
    if (!(wi > 1e-3f)) continue;
    const LegAngles q = LegKinematics::leg_angles(s.q_rad, leg);
    const LegAngles qd = LegKinematics::leg_angles(s.qd_rad_s, leg);
    const Vec3 p = kin_.foot_position(leg, q);
    const Vec3 dq(qd.hip_rad, qd.thigh_rad, qd.calf_rad);
    const Vec3 v_foot_rel = kin_.jacobian(leg, q) * dq;
    // The foot is a sphere that rolls: its bottom point stands still, so its centre moves at
    // -omega_foot x (r * g_b) (g_b: unit gravity, r g_b from the centre to the ground).
    const float c0 = std::cos(q.hip_rad), s0 = std::sin(q.hip_rad);
    const Vec3 omega_foot = omega + Vec3(qd.hip_rad, 0.0f, 0.0f) +
                            (qd.thigh_rad + qd.calf_rad) * Vec3(0.0f, c0, s0);
    const Vec3 v_centre = -omega_foot.cross(r_foot_g);
    sum += wi * (v_centre - (v_foot_rel + omega.cross(p)));
    wsum += wi;
  }
  est_.stance_weight = wsum;
  if (wsum < 0.05f) return;  // flight: hold
  const Vec3 v_yaw = base_to_yaw_aligned(est_.attitude) * (sum / wsum);
  if (!std::isfinite(v_yaw.x()) || !std::isfinite(v_yaw.y()) || !std::isfinite(v_yaw.z())) return;
  est_.v_raw_yaw_mps = v_yaw;
  const float a = tau_s_ > 0.0f ? dt_s / (tau_s_ + dt_s) : 1.0f;
  est_.v_yaw_mps += a * (v_yaw - est_.v_yaw_mps);
}

}  // namespace quadfx::fw
