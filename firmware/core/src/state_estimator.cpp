#include "quadfx/fw/state_estimator.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "quadfx/fw/fastmath.hpp"
#include "quadfx/fw/joint_lanes.hpp"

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
  float cr, sr, cp, sp;
#if QUADFX_FW_MVE
  // Helium: roll and pitch in two lanes of one lanes::sin_cos (the same bits as sin_cos).
  if (std::fabs(att.roll_rad) < 200.0f && std::fabs(att.pitch_rad) < 200.0f) {
    // (Lanes in and out by vsetq/vgetq: GCC 12 may move a scalar reload of an array above the
    // vst1q that wrote it.)
    float32x4_t s, c;
    lanes::sin_cos(vsetq_lane_f32(att.pitch_rad, vdupq_n_f32(att.roll_rad), 1), s, c);
    sr = vgetq_lane_f32(s, 0);
    cr = vgetq_lane_f32(c, 0);
    sp = vgetq_lane_f32(s, 1);
    cp = vgetq_lane_f32(c, 1);
  } else
#endif
  {
    sin_cos(att.roll_rad, sr, cr);
    sin_cos(att.pitch_rad, sp, cp);
  }
  Mat3 rx, ry;
  rx << 1.0f, 0.0f, 0.0f, 0.0f, cr, -sr, 0.0f, sr, cr;
  ry << cp, 0.0f, sp, 0.0f, 1.0f, 0.0f, -sp, 0.0f, cp;
  return ry * rx;
}

void StateEstimator::update(const Sensors& s, const LegVec& w, float dt_s, const JointVec* tau_nm,
                            float load_floor_n, bool hold_only) noexcept {
  est_.attitude = attitude_from_gravity(s.projected_gravity);
  r_yaw_ = base_to_yaw_aligned(est_.attitude);
  jac_valid_.fill(false);
  const Vec3 omega(s.omega_body_rad_s[0], s.omega_body_rad_s[1], s.omega_body_rad_s[2]);
  Vec3 g_b(s.projected_gravity[0], s.projected_gravity[1], s.projected_gravity[2]);
  const float gn = g_b.norm();
  g_b = gn > 1e-6f && std::isfinite(gn) ? Vec3(g_b / gn) : Vec3(0.0f, 0.0f, -1.0f);
  const Vec3 r_foot_g = foot_radius_m_ * g_b;
  const bool weigh_loads = tau_nm != nullptr && load_floor_n > 0.0f;
  hold_only_ = load_floor_n > 0.0f && hold_only;  // without torques: the last loads
  Vec3 sum = Vec3::Zero(), sum_hold = Vec3::Zero();
  float wsum = 0.0f, sq_xy = 0.0f, wsum_hold = 0.0f;
  std::array<bool, kNumLegs> fn_now_valid{};
  for (int leg = 0; leg < kNumLegs; ++leg) {
    float wi = w[static_cast<unsigned>(leg)];
    if (!(wi > 1e-3f)) continue;
    float w_hold = 0.0f;
    const LegAngles q = LegKinematics::leg_angles(s.q_rad, leg);
    const LegAngles qd = LegKinematics::leg_angles(s.qd_rad_s, leg);
    // One set of sin/cos for the foot position, the Jacobian and the hip axis.
    const auto k = static_cast<unsigned>(leg);
    Vec3 p;
    float c0 = 0.0f, s0 = 0.0f;
    kin_.foot_and_jacobian(leg, q, p, jac_[k], &c0, &s0);
    jac_valid_[k] = true;
    if (weigh_loads) {
      // J^-1 g_b from the adjugate, whose columns are the cross products of J's rows.
      const Mat3& J = jac_[k];
      const Vec3 r0 = J.row(0).transpose(), r1 = J.row(1).transpose(), r2 = J.row(2).transpose();
      const Vec3 c12 = r1.cross(r2);
      const float det = r0.dot(c12);
      float load = 0.0f;  // a singular leg (knee straight) carries no evidence
      if (det > 1e-6f || det < -1e-6f) {
        const auto j0 = static_cast<unsigned>(leg * kJointsPerLeg);
        const Vec3 tau((*tau_nm)[j0], (*tau_nm)[j0 + 1], (*tau_nm)[j0 + 2]);
        const Vec3 adj_g = g_b.x() * c12 + g_b.y() * r2.cross(r0) + g_b.z() * r0.cross(r1);
        const float fn_now = tau.dot(adj_g) / det;  // -tau . J^-1 u with u = -g_b
        const float fn = fn_valid_[k] && fn_prev_[k] < fn_now ? fn_prev_[k] : fn_now;
        fn_prev_[k] = fn_now;
        fn_now_valid[k] = true;
        load = (fn - load_floor_n) / load_floor_n;
        load = !(load > 0.0f) ? 0.0f : (load > kMaxLoadWeight ? kMaxLoadWeight : load);
      }
      load_prev_[k] = load;
      if (hold_only_) {
        w_hold = wi * load;
      } else {
        wi *= load;
        if (!(wi > 1e-3f)) continue;
      }
    } else if (hold_only_) {
      // No torques this update: each leg weighs with its load of the last update that read them.
      w_hold = fn_valid_[k] ? wi * load_prev_[k] : 0.0f;
    }
    const Vec3 dq(qd.hip_rad, qd.thigh_rad, qd.calf_rad);
    const Vec3 v_foot_rel = jac_[k] * dq;
    // The foot is a sphere that rolls: its bottom point stands still, so its centre moves at
    // -omega_foot x (r * g_b) (g_b: unit gravity, r g_b from the centre to the ground).
    const Vec3 omega_foot = omega + Vec3(qd.hip_rad, 0.0f, 0.0f) +
                            (qd.thigh_rad + qd.calf_rad) * Vec3(0.0f, c0, s0);
    const Vec3 v_centre = -omega_foot.cross(r_foot_g);
    const Vec3 v_i = v_centre - (v_foot_rel + omega.cross(p));
    sum += wi * v_i;
    sq_xy += wi * (v_i.x() * v_i.x() + v_i.y() * v_i.y());
    wsum += wi;
    if (hold_only_) {
      sum_hold += w_hold * v_i;
      wsum_hold += w_hold;
    }
  }
  if (weigh_loads) fn_valid_ = fn_now_valid;  // an update without torques keeps the last readings
  est_.stance_weight = wsum;
  est_.foot_spread_mps = 0.0f;
  if (wsum < 0.05f) return;  // flight: hold
  const Vec3 v_mean = sum / wsum;
  const Vec3 v_yaw = r_yaw_ * v_mean;
  if (!std::isfinite(v_yaw.x()) || !std::isfinite(v_yaw.y()) || !std::isfinite(v_yaw.z())) return;
  const float var = sq_xy / wsum - (v_mean.x() * v_mean.x() + v_mean.y() * v_mean.y());
  est_.foot_spread_mps = var > 0.0f ? std::sqrt(var) : 0.0f;
  spread_sum_ += est_.foot_spread_mps;
  ++spread_updates_;
  est_.v_raw_yaw_mps = v_yaw;
  const float a = tau_s_ > 0.0f ? dt_s / (tau_s_ + dt_s) : 1.0f;
  est_.v_yaw_mps += a * (v_yaw - est_.v_yaw_mps);
  if (hold_only_ && wsum_hold >= 0.05f) {  // no loaded foot: the hold's velocity holds
    const Vec3 v_hold = r_yaw_ * (sum_hold / wsum_hold);
    if (std::isfinite(v_hold.x()) && std::isfinite(v_hold.y()) && std::isfinite(v_hold.z())) {
      est_.v_hold_yaw_mps += a * (v_hold - est_.v_hold_yaw_mps);
    }
  }
}

}  // namespace quadfx::fw
