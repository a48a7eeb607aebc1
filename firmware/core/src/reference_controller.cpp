#include "quadfx/fw/reference_controller.hpp"

#include <Eigen/LU>
#include <cmath>

#include "quadfx/fw/command_limits.hpp"
#include "quadfx/fw/fastmath.hpp"
#include "quadfx/fw/pd.hpp"

namespace quadfx::fw {

namespace {

constexpr float kPi = 3.14159265358979323846f;
constexpr float kGravity = 9.81f;

float smoothstep(float s) noexcept { return s * s * (3.0f - 2.0f * s); }

}  // namespace

ReferenceGait::ReferenceGait(const RobotDescription& robot, const ReferenceGains& gains) noexcept
    : robot_(&robot),
      gains_(gains),
      kin_(robot),
      schedule_(gains.contact_mode, gains.contact_smoothness),
      estimator_(robot, gains.estimator_tau_s) {
  reset();
}

Vec2f ReferenceGait::stance_point(int leg, Gait gait) const noexcept {
  const auto g = static_cast<unsigned>(gait) < static_cast<unsigned>(kNumGaits)
                     ? static_cast<unsigned>(gait)
                     : 1u;
  Vec2f r = nominal_stance_point(*robot_, leg);
  r.x *= gains_.stance_length_scale[g];
  const float w = gains_.stance_half_width_m[g];
  if (w > 0.0f) r.y = leg_side(leg) * w;
  return r;
}

float trajectory_duty(const ReferenceGains& gains, Gait gait, float duty, float freq_hz) noexcept {
  const auto gi = static_cast<unsigned>(gait) < static_cast<unsigned>(kNumGaits) ? static_cast<unsigned>(gait) : 1u;
  const float d = clampf(finite_or(duty, 0.5f), 0.05f, 0.95f);
  const float longest = gains.min_trajectory_duty[gi] > d ? gains.min_trajectory_duty[gi] : d;
  const float lo = gains.long_stance_full_hz;
  const float hi = gains.long_stance_off_hz;
  float w = 1.0f;  // share of the longer stance kept at this frequency
  if (hi > lo) {
    w = clampf((hi - finite_or(freq_hz, lo)) / (hi - lo), 0.0f, 1.0f);
  }
  return clampf(d + w * (longest - d), 0.05f, 0.95f);
}

void ReferenceGait::reset() noexcept {
  clock_.set_transition_rate(gains_.gait_transition_rate);
  const float depth_m = robot_->nominal_base_height_m - robot_->foot_radius_m;
  clock_.reset(0.0f, Gait::Trot);
  estimator_.reset();
  q_ref_ = robot_->default_q_rad;
  q_des_sent_ = q_ref_;
  tau_ff_.fill(0.0f);
  qd_ref_.fill(0.0f);
  contact_.fill(1.0f);
  stance_.fill(true);
  for (int leg = 0; leg < kNumLegs; ++leg) {
    const auto k = static_cast<unsigned>(leg);
    const Vec2f r = nominal_stance_point(*robot_, leg);
    touchdown_pos_[k] = Vec3(r.x, r.y, -depth_m);
    liftoff_pos_[k] = touchdown_pos_[k];
    liftoff_phase_[k] = 0.5f;
    stance_time_s_[k] = 0.0f;
    foothold_xy_[k] = r;
    target_yaw_[k] = kin_.foot_position(leg, LegKinematics::leg_angles(q_ref_, leg));
    target_base_[k] = target_yaw_[k];
  }
  v_integral_ = Vec2f{0.0f, 0.0f};
  heading_rate_.reset();
  heading_est_rad_ = 0.0f;
  heading_cmd_rad_ = 0.0f;
  time_s_ = 0.0f;
  v_ramped_ = Vec2f{0.0f, 0.0f};
  stride_capped_ = false;
  first_update_ = true;
}

void ReferenceGait::update(const Sensors& s, const Commands& c_in, float dt_s, bool weigh_loads,
                           const float* heading_rate_rad_s) noexcept {
  // Sanitise commands: the controller never fails, whatever it is told.
  // To the one command table (quadfx/fw/command_limits.hpp), non-finite -> the default.
  const CommandTable& L = kCommandLimits;
  const Commands def{};
  const float freq = L.freq_hz.clamp(finite_or(c_in.freq_hz, def.freq_hz));
  const float duty = L.duty.clamp(finite_or(c_in.duty, def.duty));  // of the schedule
  const float vx_target = L.vx_mps.clamp(finite_or(c_in.vx_mps, def.vx_mps));
  const float vy_target = L.vy_mps.clamp(finite_or(c_in.vy_mps, def.vy_mps));
  const float wz_cmd = L.wz_rad_s.clamp(finite_or(c_in.wz_rad_s, def.wz_rad_s));
  // The table's CoM range is the operator's; the stance the IK reaches is narrower.
  const float h_off = clampf(L.com_height_offset_m.clamp(finite_or(c_in.com_height_offset_m, 0.0f)), -0.15f, 0.05f);
  float h_swing = L.swing_height_m.clamp(finite_or(c_in.swing_height_m, def.swing_height_m));
  const float pitch_cmd = L.pitch_rad.clamp(finite_or(c_in.pitch_rad, def.pitch_rad));
  const float dt = clampf(finite_or(dt_s, 0.0f), 0.0f, 0.1f);

  // 1-2: clock and schedule.
  if (first_update_) {
    clock_.reset(0.0f, c_in.gait);
  } else {
    clock_.advance(freq, dt, c_in.gait);
    time_s_ += dt;
  }
  if (gains_.startup_s > 0.0f && time_s_ < gains_.startup_s) h_swing *= time_s_ / gains_.startup_s;
  const LegVec& phi = clock_.foot_phase();
  schedule_.evaluate(phi, duty, contact_);

  // 3: state estimate, trusting the feet the schedule puts firmly on the ground: the weight
  // 2C - 1 (clamped at 0) leaves out feet around touchdown and lift-off, which move.
  // The trajectories may use a longer stance than commanded (min_trajectory_duty).
  const auto gi = static_cast<unsigned>(clock_.gait()) < static_cast<unsigned>(kNumGaits)
                      ? static_cast<unsigned>(clock_.gait())
                      : 1u;
  const float d_traj = trajectory_duty(gains_, clock_.gait(), duty, freq);
  LegVec trust{};
  if (d_traj == duty) {
    trust = contact_;  // same schedule (e.g. trot): no second evaluation
  } else {
    schedule_.evaluate(phi, d_traj, trust);
  }
  for (unsigned i = 0; i < static_cast<unsigned>(kNumLegs); ++i) {
    trust[i] = clampf(2.0f * trust[i] - 1.0f, 0.0f, 1.0f);
  }
  if (gains_.odometry_load_floor_n > 0.0f && !first_update_ && (weigh_loads || !gains_.odometry_load_hold_only)) {
    // The torques the drivers produce now: the last targets sent, the reference's velocity
    // target and feed-forward of the last update (steps 6 - 7 below have not run yet); only
    // the trusted legs' are read.
    JointVec tau{};
    for (unsigned i = 0; i < static_cast<unsigned>(kNumLegs); ++i) {
      if (!(trust[i] > 1e-3f)) continue;
      for (unsigned jl = 0; jl < static_cast<unsigned>(kJointsPerLeg); ++jl) {
        const unsigned j = i * static_cast<unsigned>(kJointsPerLeg) + jl;
        const float t = pd_torque(gains_.kp_nm_rad, gains_.kd_nm_s_rad, q_des_sent_[j], qd_ref_[j], tau_ff_[j],
                                  s.q_rad[j], s.qd_rad_s[j]);
        tau[j] = motor_torque(t, s.qd_rad_s[j], robot_->limits[jl]);
      }
    }
    estimator_.update(s, trust, dt, &tau, gains_.odometry_load_floor_n, gains_.odometry_load_hold_only);
  } else {
    // No torques: with the floor on the hold alone, its odometry weighs the last loads.
    estimator_.update(s, trust, dt, nullptr, gains_.odometry_load_floor_n, gains_.odometry_load_hold_only);
  }
  const StateEstimate& est = estimator_.estimate();

  // Commanded velocity, rate-limited (a step from 0 to 1.5 m/s would tip the robot over).
  if (first_update_) v_ramped_ = Vec2f{0.0f, 0.0f};
  const float dv = gains_.max_accel_mps2 > 0.0f ? gains_.max_accel_mps2 * dt : 1e9f;
  v_ramped_.x += clampf(vx_target - v_ramped_.x, -dv, dv);
  v_ramped_.y += clampf(vy_target - v_ramped_.y, -dv, dv);
  const float vx_cmd = v_ramped_.x;
  const float vy_cmd = v_ramped_.y;

  // Velocity and heading corrections.
  const float heading_rate = heading_rate_rad_s != nullptr ? *heading_rate_rad_s : heading_rate_.update(s);
  if (!first_update_) {
    const float imax = gains_.velocity_i_max_mps;
    // Integrate only while the last sweep was not capped (no wind-up against the cap).
    const float ki = stride_capped_ ? 0.0f : gains_.k_velocity_i;
    v_integral_.x = clampf(v_integral_.x + ki * (vx_cmd - est.v_yaw_mps.x()) * dt, -imax, imax);
    v_integral_.y = clampf(v_integral_.y + ki * (vy_cmd - est.v_yaw_mps.y()) * dt, -imax, imax);
    if (!std::isfinite(v_integral_.x) || !std::isfinite(v_integral_.y)) v_integral_ = Vec2f{0, 0};
    heading_est_rad_ += finite_or(heading_rate, 0.0f) * dt;
    heading_cmd_rad_ += wz_cmd * dt;
    // Keep the two close (no wind-up, no wrap): the error is what matters.
    const float err = heading_cmd_rad_ - heading_est_rad_;
    if (err > 0.5f) heading_cmd_rad_ = heading_est_rad_ + 0.5f;
    if (err < -0.5f) heading_cmd_rad_ = heading_est_rad_ - 0.5f;
    heading_est_rad_ -= heading_cmd_rad_;
    heading_cmd_rad_ = 0.0f;
  }
  float vx = vx_cmd + v_integral_.x;
  float vy = vy_cmd + v_integral_.y;
  float stride_cap = 1.0f;
  // Stride cap: a stance sweep longer than the legs can carry at this frequency tips the
  // robot over (trot at 2 Hz fails beyond ~1.1 m/s); the sweep is shortened instead and the
  // speed saturates at max_stride * f / d (the learned residual may go beyond).
  {
    const float t_st = d_traj / freq;
    const float stride = std::sqrt(vx * vx + vy * vy) * t_st;
    if (gains_.max_stride_m > 0.0f && stride > gains_.max_stride_m) {
      const float k = gains_.max_stride_m / stride;
      vx *= k;
      vy *= k;
      stride_cap = k;
    }
  }
  stride_capped_ = stride_cap < 1.0f;
  // What the feedback compares the estimate with: the command as far as the cap lets it go.
  const float vx_ref = vx_cmd * stride_cap;
  const float vy_ref = vy_cmd * stride_cap;
  const float wz = wz_cmd + gains_.k_heading * (heading_cmd_rad_ - heading_est_rad_);

  // 4: foot targets in the yaw-aligned frame.
  const float t_stance = d_traj / freq;
  const float z_stance = -(robot_->nominal_base_height_m + h_off - robot_->foot_radius_m);
  FootholdCommand fc{vx, vy, wz, t_stance};
  const Vec2f v_meas{est.v_yaw_mps.x(), est.v_yaw_mps.y()};
  std::array<Vec3, kNumLegs> vel_yaw{};
  for (int leg = 0; leg < kNumLegs; ++leg) {
    const auto k = static_cast<unsigned>(leg);
    const Vec2f r = stance_point(leg, clock_.gait());
    const float vhx = vx - wz * r.y;
    const float vhy = vy + wz * r.x;
    bool stance = GaitClock::in_stance(phi[k], d_traj);
    // A phase jump (gait switch) that would start a swing in the last tenth of the cycle leaves
    // no time to swing: the foot stays on the ground until the wrap starts its next stance.
    if (!stance && stance_[k] && !first_update_ && phi[k] > 0.9f) stance = true;
    Vec3 p;
    if (stance) {
      if (first_update_) {
        // At start the feet stand where the default pose put them (the robot's nominal stance
        // point); a gait with its own stance geometry moves them there one swing at a time.
        const Vec2f n = nominal_stance_point(*robot_, leg);
        touchdown_pos_[k] = Vec3(n.x, n.y, z_stance);
        stance_time_s_[k] = 0.0f;
      } else if (!stance_[k]) {
        // Touchdown: the stance starts where the swing target was (normally on the ground;
        // after a phase jump, e.g. a gait switch, possibly in the air: it then comes down).
        touchdown_pos_[k] = target_yaw_[k];
        stance_time_s_[k] = 0.0f;
      } else {
        stance_time_s_[k] += dt;
      }
      const float ts = stance_time_s_[k];
      // Height: from the touchdown height to the stance height within kSettle_s.
      constexpr float kSettle_s = 0.05f;
      const float w = ts < kSettle_s ? 1.0f - ts / kSettle_s : 0.0f;
      const float z = z_stance + (touchdown_pos_[k].z() - z_stance) * w;
      p = Vec3(touchdown_pos_[k].x() - vhx * ts, touchdown_pos_[k].y() - vhy * ts, z);
      vel_yaw[k] = Vec3(-vhx, -vhy, ts < kSettle_s ? -(touchdown_pos_[k].z() - z_stance) / kSettle_s : 0.0f);
    } else {
      if (stance_[k] || first_update_) {
        // Lift-off: the swing starts where the stance target was, at this phase (normally
        // d_traj; anywhere after a phase jump), and always ends at touchdown (phi -> 1).
        if (first_update_) {
          const Vec2f n = nominal_stance_point(*robot_, leg);
          liftoff_pos_[k] = Vec3(n.x, n.y, z_stance);
        } else {
          liftoff_pos_[k] = target_yaw_[k];
        }
        liftoff_phase_[k] = phi[k] < 0.99f ? phi[k] : 0.99f;
        swing_target_xy_[k] = Vec2f{liftoff_pos_[k].x(), liftoff_pos_[k].y()};
        swing_target_init_[k] = false;
      }
      const float phi_lo = liftoff_phase_[k];
      const float sw = clampf((phi[k] - phi_lo) / (1.0f - phi_lo), 0.0f, 1.0f);
      Vec2f fh = commanded_foothold(r, fc);
      fh.x += gains_.k_raibert_s * (v_meas.x - vx_ref);
      fh.y += gains_.k_raibert_s * (v_meas.y - vy_ref);
      // The foothold moves with the commands (T_stance jumps with a gait, duty or frequency
      // change): follow it at most kFootholdRate so the swing end never jumps.
      {
        constexpr float kFootholdRate_mps = 3.0f;
        Vec2f& tgt = swing_target_xy_[k];
        if (!swing_target_init_[k]) {
          tgt = fh;
          swing_target_init_[k] = true;
        } else {
          const float m = kFootholdRate_mps * dt;
          tgt.x += clampf(fh.x - tgt.x, -m, m);
          tgt.y += clampf(fh.y - tgt.y, -m, m);
        }
        fh = tgt;
      }
      const float b = smoothstep(sw);
      float sin_sw, cos_sw;  // of 2 pi sw
      sin_cos(2.0f * kPi * sw, sin_sw, cos_sw);
      const Vec3& lo = liftoff_pos_[k];
      p = Vec3(lo.x() + (fh.x - lo.x()) * b, lo.y() + (fh.y - lo.y()) * b,
               lo.z() + (z_stance - lo.z()) * b +
                   h_swing * 0.5f * (1.0f - cos_sw));
      const float ds_dt = freq / (1.0f - phi_lo);
      const float db_dt = 6.0f * sw * (1.0f - sw) * ds_dt;
      vel_yaw[k] = Vec3((fh.x - lo.x()) * db_dt, (fh.y - lo.y()) * db_dt,
                        (z_stance - lo.z()) * db_dt +
                            h_swing * kPi * sin_sw * ds_dt);
    }
    stance_[k] = stance;
    target_yaw_[k] = p;
    foothold_xy_[k] = commanded_foothold(r, FootholdCommand{vx_cmd, vy_cmd, wz_cmd, t_stance});
  }

  // 5: attitude correction, 6: IK.
  Attitude des;
  // The targets are placed for a body attitude between the measured one (k = 0: the legs
  // follow the body, feet reach the ground whatever its tilt) and the commanded one (k = 1:
  // the legs level the body); k > 1 over-corrects.
  const float k_att = gains_.k_attitude;
  des.roll_rad = clampf(est.attitude.roll_rad + k_att * (0.0f - est.attitude.roll_rad), -0.5f, 0.5f);
  des.pitch_rad = clampf(est.attitude.pitch_rad + k_att * (pitch_cmd - est.attitude.pitch_rad),
                         -0.6f, 0.6f);
  const Mat3 r_des_t = base_to_yaw_aligned(des).transpose();
  for (int leg = 0; leg < kNumLegs; ++leg) {
    const auto k = static_cast<unsigned>(leg);
    target_base_[k] = r_des_t * target_yaw_[k];
    LegAngles a = LegKinematics::leg_angles(q_ref_, leg);
    LegTrig trig;  // sin/cos of a, from the IK geometry when it needed no clamping
    (void)kin_.inverse_clamped(leg, target_base_[k], a, trig);
    LegKinematics::set_leg_angles(q_ref_, leg, a);
    LegAngles qd{};
    if (gains_.velocity_feedforward) {
      const Mat3 J = kin_.jacobian(leg, trig);
      // Determinant (cofactor expansion, as inverse() computes it) and inverse in one go.
      Mat3 J_inv;
      float det = 0.0f;
      bool invertible = false;
      J.computeInverseAndDetWithCheck(J_inv, det, invertible, 1e-5f);
      if (invertible) {
        const Vec3 w = J_inv * (r_des_t * vel_yaw[k]);
        const float lim = 0.5f * robot_->limits[1].qd_max_rad_s;
        qd = LegAngles{clampf(finite_or(w.x(), 0.0f), -lim, lim),
                       clampf(finite_or(w.y(), 0.0f), -lim, lim),
                       clampf(finite_or(w.z(), 0.0f), -lim, lim)};
      }
    }
    LegKinematics::set_leg_angles(qd_ref_, leg, qd);
  }

  // 7: gravity feed-forward on the measured configuration.
  tau_ff_.fill(0.0f);
  if (gains_.gravity_feedforward) {
    float csum = 0.0f;
    for (float ci : contact_) csum += ci;
    if (csum > 0.05f) {
      const Mat3 r_meas_t = estimator_.yaw_rotation().transpose();  // base_to_yaw_aligned(est.attitude)
      const float mg = total_mass_kg(*robot_) * kGravity * gains_.gravity_ff_scale[gi];
      for (int leg = 0; leg < kNumLegs; ++leg) {
        const auto k = static_cast<unsigned>(leg);
        if (contact_[k] < 1e-3f) continue;
        const Vec3 f_base = r_meas_t * Vec3(0.0f, 0.0f, -mg * contact_[k] / csum);
        // The estimator already has J at the measured angles for the legs it trusted.
        Mat3 Jm;
        if (!estimator_.measured_jacobian(leg, Jm)) {
          Jm = kin_.jacobian(leg, LegKinematics::leg_angles(s.q_rad, leg));
        }
        const Vec3 tau = Jm.transpose() * f_base;
        for (int j = 0; j < kJointsPerLeg; ++j) {
          const auto idx = static_cast<unsigned>(joint_index(leg, j));
          const float lim = robot_->limits[static_cast<unsigned>(j)].tau_max_nm;
          tau_ff_[idx] = clampf(finite_or(tau(j), 0.0f), -lim, lim);
        }
      }
    }
  }
  if (gains_.odometry_load_floor_n > 0.0f) q_des_sent_ = q_ref_;
  first_update_ = false;
}

void ReferenceGait::actuation(Actuation& out) const noexcept {
  out.q_des_rad = q_ref_;
  out.qd_des_rad_s = qd_ref_;
  out.kp_nm_rad.fill(gains_.kp_nm_rad);
  out.kd_nm_s_rad.fill(gains_.kd_nm_s_rad);
  out.tau_ff_nm = tau_ff_;
}

void ReferenceController::reset() noexcept {
  gait_.reset();
  telemetry_ = Telemetry{};
  steps_ = 0;
}

void ReferenceController::reference_targets(const Sensors& sensors, const Commands& commands,
                                            JointVec& q_ref) noexcept {
  gait_.update(sensors, commands, Rates::kControlDt);
  q_ref = gait_.q_ref();
}

void ReferenceController::step(const Sensors& sensors, const Commands& commands,
                               Actuation& out) noexcept {
  gait_.update(sensors, commands, Rates::kControlDt);
  gait_.actuation(out);
  ++steps_;
  telemetry_.foot_phase = gait_.clock().foot_phase();
  telemetry_.desired_contact = gait_.desired_contact();
  telemetry_.com_height_offset_m = commands.com_height_offset_m;
  telemetry_.friction_estimate = 0.0f;
  const Vec3& v_odo = gait_.state_estimator().estimate().v_yaw_mps;
  telemetry_.odometry_v_mps = {v_odo.x(), v_odo.y()};
  telemetry_.policy_steps = steps_ / static_cast<std::uint32_t>(Rates::kDecimation);
}

}  // namespace quadfx::fw
