// Everything between a network and the Actuation, shared by the trainer and the firmware.
//
// Per policy step (Rates::kPolicyHz, dt = Rates::kPolicyDt):
//   [estimator_input(s, c, in)]   -- optional, BEFORE prepare: phases and last action of the
//                                    previous step, as the estimator was trained
//   prepare(s, c, obs)            -- shapes the velocity command (rate limit
//                                    command_accel_mps2), advances the gait clock and the
//                                    reference gait by dt, contact schedule, builds the
//                                    58-float observation
//   action = network(obs)
//   apply(action, out)            -- residual on the reference gait:
//        a      = clip(action, -kActionClip, kActionClip)             (stored as last action)
//        q_des  = clamp(q_ref + kActionScale * a, q_min, q_max)
//        qd_des = 0, Kp/Kd/tau_ff as the reference gait (reference_controller.hpp)
// Between policy steps the caller holds the Actuation (decimation 4 at 200 Hz).
//
// Scale 0.25 rad per unit action (walk-these-ways) and clip 3 (so the policy can move a joint
// up to 0.75 rad from the reference): a zero action is the reference gait itself, which walks
// by itself, so training starts from a gait rather than from a standing pose.
#pragma once

#include "quadfx/fw/observation.hpp"
#include "quadfx/fw/reference_controller.hpp"

namespace quadfx::fw {

struct PolicyConfig {
  float action_scale_rad = 0.25f;
  float action_clip = 3.0f;
  ReferenceGains reference{};
  /// false: the reference gait is updated once per policy step (prepare advances it by
  ///        kPolicyDt) and q_des is held for the kDecimation control steps.
  /// true:  the caller also calls control_step() on each of the other kDecimation - 1 control
  ///        steps; the reference then moves at the control rate (prepare and each
  ///        control_step advance it by kControlDt) under the held residual. Measured in Bullet
  ///        (zero action, 20 s): at 50 Hz pace falls (in place and at 0.5 m/s) and trot at
  ///        1.0 m/s falls after 15 s; at 200 Hz all walk (see reference_controller.hpp).
  /// PolicyCore itself counts control_step() calls: prepare() advances the reference by what is
  /// left of the policy period, so the clock is right either way. The flag tells the firmware
  /// controllers whether to call control_step(); the trainer must do the same as they do.
  /// Default true: a residual policy should start from a reference that walks on its own.
  bool reference_at_control_rate = true;
  /// The planar velocity command (vx, vy) the policy, the reference gait and the estimator see
  /// follows the caller's at most this fast, m/s^2 (0: passed through). A step from 0 to
  /// 1.5 m/s on a mu 0.25 floor tips the robot over in 2 of 5 seeds (trot, 3 Hz, shipped
  /// policy): the policy pushes for the full speed at once. Rate-limited at 1 m/s^2, none of
  /// 20 seeds falls. 0.5 m/s^2 (0.05 g, a third of what mu 0.15 allows) because the start
  /// on slippery floors still fell: trot 1.0 m/s, first 6 s, seeds 1-30, falls at 1 / 0.5 m/s^2
  /// 9 / 2 on mu 0.15 and 5 / 1 on mu 0.2 (host_sim/train/README.md). The reference gait's own
  /// foot-target ramp (ReferenceGains::max_accel_mps2) comes on top.
  float command_accel_mps2 = 0.5f;
  /// Heading hold (legged_gym's heading command, on a yaw-rate command): the yaw-rate command
  /// the policy and the reference gait see is wz + heading_gain * (psi_ref - psi), where psi_ref
  /// integrates the caller's wz and psi the heading's rate from the IMU (the ZYX Euler yaw
  /// rate from the gyro and the projected gravity) every control period; the command is
  /// updated once per policy step and clipped to +-heading_wz_max_rad_s. psi_ref is held within
  /// +-heading_error_max_rad of psi, so a robot that was spun round is not wound back a full turn.
  /// On at 1 /s, as the last stage of host_sim/train/regenerate-weights.sh trains the shipped
  /// policy: a zero yaw command holds the heading and a nonzero one is followed on average
  /// (the heading integrates it). 0: off (the caller's yaw rate passes through).
  float heading_gain = 1.0f;            // (rad/s) per rad
  float heading_error_max_rad = 0.5f;
  float heading_wz_max_rad_s = 1.0f;
  /// Position hold, the heading hold's planar counterpart: the velocity command the policy and
  /// the reference gait see is the shaped one plus position_gain * e, e the shaped command
  /// integrated against the leg odometry every control period (in the yaw-aligned frame,
  /// turned with the heading), held within +-position_error_max_m per axis; the correction is
  /// updated once per policy step and clipped to +-position_v_max_mps per axis, and its
  /// component along the commanded path first to +-position_v_max_along_mps. It closes on
  /// the odometry, so it needs one that sees where the feet carry load
  /// (ReferenceGains::odometry_load_floor_n, on the hold's odometry alone); where the feet
  /// slide the odometry does not see the body's motion (on mu 0.1 it reads 15 - 20 % fast):
  /// along the path the bound keeps the hold from slowing the robot by as much (trot 1.0 -
  /// 2.0 m/s on mu 0.1: 82 - 92 % of the commanded progress unbounded, 92 - 97 % at 0.15 m/s)
  /// while it still takes out most of the policy's own speed error on grippy floors
  /// (docs/decisions/position-hold.md).
  /// On at 0.5 /s, as the last stage of host_sim/train/regenerate-weights.sh trains the shipped
  /// policy. 0: off.
  float position_gain = 0.5f;           // (m/s) per m
  float position_error_max_m = 0.5f;
  float position_v_max_mps = 0.3f;
  float position_v_max_along_mps = 0.15f;  // along the path, before the turn into the body frame
};

class PolicyCore {
 public:
  static constexpr float kDefaultActionScale = 0.25f;
  static constexpr float kDefaultActionClip = 3.0f;

  explicit PolicyCore(const RobotDescription& robot = kGo1,
                      const PolicyConfig& config = PolicyConfig{}) noexcept;

  void reset() noexcept;

  /// Estimator input from the current state (call before prepare() in the same policy step).
  /// Its velocity command is the shaped one of the last prepare() (see command_accel_mps2).
  void estimator_input(const Sensors& sensors, const Commands& commands,
                       float input[kEstimatorInputSize]) const noexcept;

  /// Advance one policy step and build the observation. The velocity command is shaped first
  /// (command_accel_mps2) and the yaw rate goes through the heading hold (heading_gain);
  /// everything downstream of this call sees the shaped command.
  void prepare(const Sensors& sensors, const Commands& commands,
               float obs[kPolicyObsSize]) noexcept;

  /// Compose the residual action with the reference targets into `out` (every field).
  void apply(const float action[kActionSize], Actuation& out) noexcept;

  /// Only with config.reference_at_control_rate: one control step between policy steps.
  /// Advances the reference by kControlDt and recomposes `out` with the held (last) action.
  void control_step(const Sensors& sensors, const Commands& commands, Actuation& out) noexcept;

  const JointVec& q_ref() const noexcept { return reference_.q_ref(); }
  const JointVec& q_des() const noexcept { return q_des_; }
  const JointVec& last_action() const noexcept { return last_action_; }
  const ReferenceGait& reference() const noexcept { return reference_; }
  const PolicyConfig& config() const noexcept { return config_; }
  const Telemetry& telemetry() const noexcept { return telemetry_; }
  /// Planar velocity command after shaping (last prepare()), m/s.
  Vec2f shaped_velocity() const noexcept { return shaped_v_; }
  /// Planar velocity correction of the position hold (last prepare()), m/s (0 with it off).
  Vec2f held_velocity_correction() const noexcept { return held_v_; }
  /// Commanded minus odometry displacement the position hold integrates, m (0 with it off).
  Vec2f position_error_m() const noexcept { return position_error_; }
  /// Yaw-rate command after the heading hold (last prepare()), rad/s.
  float held_yaw_rate() const noexcept { return held_wz_; }
  /// psi_ref - psi after the last prepare(), rad: the caller's yaw rate integrated against the
  /// gyro's, held within +-heading_error_max_rad; kept with the hold off too (it then changes
  /// nothing downstream).
  float heading_error_rad() const noexcept { return heading_error_; }
  /// Set by the adaptive controller (decision layer) for logging.
  void set_friction_estimate(float mu) noexcept { telemetry_.friction_estimate = mu; }

 private:
  const RobotDescription* robot_;
  PolicyConfig config_;
  ReferenceGait reference_;
  void compose(Actuation& out) noexcept;
  /// Telemetry::odometry_v_mps from the reference gait's state estimate.
  void record_odometry() noexcept;
  /// heading_error_ += (wz - psi_dot) dt, held within +-heading_error_max_rad.
  /// Returns this period's heading rate (HeadingRate), which the reference gait reads too.
  float integrate_heading(const Sensors& sensors, const Commands& raw, float dt_s) noexcept;
  /// position_error_ += (shaped command - odometry) dt in the commanded path's frame.
  /// s, c: sin and cos of heading_error_ (small_sin_cos).
  void integrate_position(const Commands& raw, float dt_s, float s, float c) noexcept;
  /// `commands` with the shaped planar velocity in place of the caller's.
  Commands shaped(const Commands& commands) const noexcept;

  int substeps_ = 0;  // control_step() calls since the last prepare()
  JointVec last_action_{};
  Vec2f shaped_v_{0.0f, 0.0f};  // rate-limited velocity command (command_accel_mps2)
  float heading_error_ = 0.0f;  // psi_ref - psi (heading hold), rad
  float held_wz_ = 0.0f;        // yaw-rate command after the heading hold
  HeadingRate heading_rate_;    // the IMU's heading rate, for the hold and the reference gait
  Vec2f position_error_{0.0f, 0.0f};  // commanded - odometry displacement (position hold), m
  Vec2f held_v_{0.0f, 0.0f};          // velocity correction of the position hold, m/s
  JointVec q_des_{};
  Telemetry telemetry_{};
};

}  // namespace quadfx::fw
