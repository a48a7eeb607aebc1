// Body state from proprioception only: attitude from the IMU's projected gravity, planar
// body velocity from the leg kinematics of the stance feet.
//
// Attitude: with R = Rz(yaw) Ry(pitch) Rx(roll), the projected gravity is
//   g_b = R^T (0, 0, -1) = (sin p, -cos p sin r, -cos p cos r)
// so pitch = asin(g_x), roll = atan2(-g_y, -g_z). Positive pitch is nose down.
// Velocity: a foot in stance is still on the ground, so the base moves at
//   v_b = v_roll_i - (J_i qd_i + omega x p_i)          (base frame, per stance foot i)
// where v_roll_i = -omega_foot_i x (r g_b) is the velocity of the centre of the rolling foot
// sphere (radius r) whose bottom point stands still; omega_foot = omega + hip, thigh and calf
// rates about their axes. Without it the estimate reads ~6% low in a 0.5 m/s trot.
// The estimate is the contact-weighted mean over feet, rotated into the yaw-aligned frame
// (Ry(pitch) Rx(roll) v_b) and low-pass filtered (first order, time constant tau_s). Without a
// stance foot (flight phase) the estimate holds its last value. There is no accelerometer in
// Sensors, so there is no inertial fusion; the filter is what smooths the stance switches.
//
// Foot spread: each stance foot gives its own v_b; while no foot slips they agree. The
// spread is the weighted RMS distance (x, y, base frame) of the per-foot values from their
// weighted mean, sqrt(sum w_i |v_i|^2 / sum w_i - |v_mean|^2): a proprioceptive slip signal
// (a foot that slides moves the body by another velocity than the feet that hold) for the
// friction estimator. Its mean over a window of updates (restart_window() .. window_spread())
// covers the control ticks of one policy period.
#pragma once

#include "quadfx/fw/kinematics.hpp"
#include "quadfx/fw/types.hpp"

namespace quadfx::fw {

struct Attitude {
  float roll_rad = 0.0f;
  float pitch_rad = 0.0f;
};

/// Roll and pitch from projected gravity (any length; normalised inside).
Attitude attitude_from_gravity(const std::array<float, 3>& projected_gravity) noexcept;

/// Rotation base -> yaw-aligned frame, Ry(pitch) Rx(roll).
Mat3 base_to_yaw_aligned(const Attitude& att) noexcept;

struct StateEstimate {
  Attitude attitude{};
  Vec3 v_yaw_mps = Vec3::Zero();     // filtered base velocity, yaw-aligned frame
  Vec3 v_raw_yaw_mps = Vec3::Zero(); // unfiltered value of the last update
  float stance_weight = 0.0f;        // sum of the contact weights used in the last update
  float foot_spread_mps = 0.0f;      // spread of the per-foot velocities, last update (0 in flight)
  // The load-weighted velocity when update() weighs the loads for the position hold alone
  // (hold_only): filtered, yaw-aligned frame; otherwise unused (hold_velocity() is v_yaw_mps).
  Vec3 v_hold_yaw_mps = Vec3::Zero();
};

class StateEstimator {
 public:
  explicit StateEstimator(const RobotDescription& robot, float tau_s = 0.05f) noexcept
      : kin_(robot), tau_s_(tau_s), foot_radius_m_(robot.foot_radius_m) {}

  void reset() noexcept {
    est_ = StateEstimate{};
    hold_only_ = false;
    r_yaw_ = Mat3::Identity();
    jac_valid_.fill(false);
    fn_valid_.fill(false);
    restart_window();
  }

  /// Starts a new window for window_spread().
  void restart_window() noexcept {
    spread_sum_ = 0.0f;
    spread_updates_ = 0;
  }
  /// Mean foot spread over the updates with stance feet since restart_window(); 0 if none.
  float window_spread() const noexcept {
    return spread_updates_ > 0 ? spread_sum_ / static_cast<float>(spread_updates_) : 0.0f;
  }

  /// contact_weight_i in [0, 1]: how much foot i is trusted to stand still (the desired
  /// contact schedule is a fine choice). dt_s is the time since the previous update.
  /// With joint torques tau_nm (what the drivers produce at s) and load_floor_n F0 > 0, each
  /// weight is also scaled by the foot's load above the floor, clamp((F_n - F0) / F0, 0,
  /// kMaxLoadWeight), F_n the smaller of this update's and the last one's normal ground force
  /// on the foot, -tau_leg . J^-1 u for a massless leg in balance (tau = J^T f, f the force the
  /// foot exerts, u the base-frame up direction). A foot the schedule calls down but that
  /// carries nothing does not count; a swinging leg whose torque flips sign every period (its
  /// PD chattering) reads low in one of the two; and the feet that carry the body, which slide
  /// least, count most.
  /// hold_only (with load_floor_n > 0): the loads weigh only hold_velocity(); v_yaw_mps,
  /// v_raw_yaw_mps, the stance weight and the foot spread stay the schedule's alone (bit for
  /// bit what they are without tau_nm), so the reference gait's loops and the estimator input
  /// do not change. An update without tau_nm then weighs hold_velocity() with each foot's load
  /// of the last update that read the torques (and keeps those readings).
  void update(const Sensors& s, const LegVec& contact_weight, float dt_s,
              const JointVec* tau_nm = nullptr, float load_floor_n = 0.0f, bool hold_only = false) noexcept;
  static constexpr float kMaxLoadWeight = 8.0f;

  const StateEstimate& estimate() const noexcept { return est_; }
  /// The velocity the position hold integrates (yaw-aligned frame): v_hold_yaw_mps when the
  /// last update had the load floor on the hold alone, else v_yaw_mps.
  const Vec3& hold_velocity() const noexcept { return hold_only_ ? est_.v_hold_yaw_mps : est_.v_yaw_mps; }

  /// base_to_yaw_aligned(estimate().attitude) of the last update (identity before the first).
  const Mat3& yaw_rotation() const noexcept { return r_yaw_; }
  /// The Jacobian at s.q_rad of the last update, for the legs that update used (weight > 1e-3);
  /// false for the others (then compute it yourself).
  bool measured_jacobian(int leg, Mat3& J) const noexcept {
    const auto k = static_cast<unsigned>(leg);
    if (k >= static_cast<unsigned>(kNumLegs) || !jac_valid_[k]) return false;
    J = jac_[k];
    return true;
  }

 private:
  LegKinematics kin_;
  float tau_s_;
  float foot_radius_m_;
  StateEstimate est_{};
  Mat3 r_yaw_ = Mat3::Identity();
  std::array<Mat3, kNumLegs> jac_{};
  std::array<bool, kNumLegs> jac_valid_{};
  std::array<float, kNumLegs> fn_prev_{};   // each leg's normal force of the last update
  std::array<bool, kNumLegs> fn_valid_{};   // (only for the legs that update weighed)
  std::array<float, kNumLegs> load_prev_{}; // each leg's load weight of that update
  float spread_sum_ = 0.0f;
  int spread_updates_ = 0;
  bool hold_only_ = false;
};

}  // namespace quadfx::fw
