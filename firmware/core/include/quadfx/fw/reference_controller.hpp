// The model half of "model + learning": a phase-driven reference gait and the controller that
// runs it alone.
//
// ReferenceGait (one update per call, any rate; 200 Hz in ReferenceController):
//  1. gait clock: g <- (g + f dt) mod 1, per-foot phases (gait.hpp);
//  2. desired contact C_i from the schedule (contact.hpp, binary or tanh), commanded duty d;
//  3. state estimate: attitude from projected gravity, planar velocity from stance-leg
//     kinematics with the rolling-foot term (state_estimator.hpp), each foot weighted by
//     max(0, 2 C_i - 1) so that feet near touchdown or lift-off do not count;
//  4. velocity command: rate-limited (max_accel), plus k_vi * integral(v_cmd - v_est) (bounded),
//     yaw rate plus k_heading * (heading_cmd - heading), the heading integrated from the IMU
//     (heading_rate.hpp); the stance sweep |v| T_stance is
//     capped at max_stride (the speed then saturates instead of the robot tipping over);
//  5. foot targets in the yaw-aligned frame (origin at the trunk, z up), trajectory duty
//     d_traj = d + w(f) (max(d, min_trajectory_duty[gait]) - d), w 1 up to 3 Hz falling
//     linearly to 0 at 4 Hz (trajectory_duty()), T_stance = d_traj / f:
//       height   z = -(nominal_base_height + com_height_offset - foot_radius)
//       stance   (phi < d_traj): p = p_touchdown - v_hip * t_since_touchdown
//                (the foot sweeps back at the velocity of its hip, v + wz x r)
//       swing    (s = (phi - phi_liftoff) / (1 - phi_liftoff), phi_liftoff = d_traj unless the
//                phase jumped, e.g. at a gait switch): xy from the lift-off point to the Raibert
//                foothold (foothold.hpp) + k_raibert (v_est - v_cmd) along a smoothstep,
//                z = z_stance + h_foot (1 - cos 2 pi s) / 2 (apex h_foot at s = 1/2; the apex
//                ramps up from 0 over startup_s after reset)
//  6. attitude: the targets are rotated into the base frame as if the body had
//     roll_des = roll + k_att * (0 - roll), pitch_des = pitch + k_att * (pitch_cmd - pitch):
//     k_att = 0 follows the measured tilt, 1 places the feet for a level body, > 1 over-corrects;
//  7. IK (clamped into the workspace and the joint limits) -> q_ref, and the target velocity
//     (analytic derivative of step 5, rotated like the targets) through J^-1 -> qd_ref, so the
//     PD's damping term pulls along the motion instead of against it;
//  8. gravity feed-forward: stance legs share gravity_ff_scale[gait] * m g in proportion to
//     C_i, tau_ff = J_i^T R^T (0, 0, -m g C_i / sum C).
//
// Gains, chosen in the Bullet sim (quadfx-sim, mu 1.0 average, 20 s): Kp 40 Nm/rad and Kd 1.5
// Nm s/rad on every joint (walk-these-ways' 20 / 0.5 sags ~3 cm in Bullet; Kd >= 2.5 goes
// unstable at 5 ms); Raibert 0.10 s; k_vi 1.0 /s (without it trot reached 0.40 of 0.50 m/s: PD
// lag and touchdown losses); heading 1.0 /s; k_att 1.0; gait switches slide the phase
// offsets at 2 cycles/s. Measured with these defaults (quadfx-sim run --controller reference
// --gait G --vx V --seconds 20, f 2 Hz unless said; speed m/s, slip cm per stance, agreement):
//   trot  0.5: 0.499, 0.23, 0.93   1.0: 0.99, 0.87, 0.94   1.5 at 3 Hz: 1.50   2.0 at 4 Hz: 2.03
//         (at 2 Hz the stride cap holds the speed near 0.99 m/s instead of falling)
//   pace  0.5: 0.46, 1.14, 0.83    bound 0.5: 0.50, 0.44, 0.76    pronk 0.5: 0.30, 2.99, 0.82
//   in place, all four gaits, and gait switches every 5 s: no fall in 20 / 40 s.
#pragma once

#include <array>

#include "quadfx/fw/contact.hpp"
#include "quadfx/fw/foothold.hpp"
#include "quadfx/fw/gait.hpp"
#include "quadfx/fw/heading_rate.hpp"
#include "quadfx/fw/kinematics.hpp"
#include "quadfx/fw/state_estimator.hpp"
#include "quadfx/fw/types.hpp"

namespace quadfx::fw {

struct ReferenceGains {
  float kp_nm_rad = 40.0f;
  float kd_nm_s_rad = 1.5f;
  float k_raibert_s = 0.10f;        // foothold shift per m/s of velocity error
  float k_attitude = 1.0f;          // 0 follow the measured tilt .. 1 level the body (step 5)
  float k_velocity_i = 1.0f;        // 1/s: integral of the velocity error added to the sweep
  float velocity_i_max_mps = 0.4f;  // bound of that integral (anti wind-up)
  float k_heading = 1.0f;           // 1/s: yaw-rate correction per rad of heading error
  bool gravity_feedforward = true;  // tau_ff from the stance legs' share of m g
  /// Share of m g fed forward per gait (pronk, trot, pace, bound): pronk lands all four feet
  /// at once, and the feed-forward on top of the landing spring makes it bounce ever higher.
  std::array<float, kNumGaits> gravity_ff_scale{{0.0f, 1.0f, 1.0f, 1.0f}};
  bool velocity_feedforward = true; // qd_des = J^-1 (foot target velocity), else qd_des = 0
  /// Lateral half-width of the stance feet per gait (pronk, trot, pace, bound), m; <= 0 takes
  /// the robot's nominal stance point (hip_offset_y + thigh_offset_y). (Narrower pace stances,
  /// 0.03..0.09 m, fell sooner in Bullet than the nominal one: left at nominal.)
  std::array<float, kNumGaits> stance_half_width_m{{0.0f, 0.0f, 0.0f, 0.0f}};
  /// Longitudinal position scale of the stance feet per gait (1 = under the hips).
  std::array<float, kNumGaits> stance_length_scale{{1.0f, 1.0f, 1.0f, 1.0f}};
  /// Shortest stance fraction the foot trajectories use per gait (pronk, trot, pace, bound),
  /// whatever the commanded duty: position-controlled legs cannot carry pace (one side on the
  /// ground, no double support) at duty 0.5 and 2 Hz. The desired contact schedule (and so
  /// the observation) keeps the commanded duty. The longer stance fades out with frequency
  /// (trajectory_duty below): full up to long_stance_full_hz, none from long_stance_off_hz.
  /// At 4 Hz the short cycle carries the gait by itself and the longer stance only shortens
  /// the swing (75 ms at 0.7). Measured, reference alone at 4 Hz, 1.5 m/s, mu 1.0 multiply,
  /// 2 seeds x 10 s: with trajectory duty 0.7 pronk, bound and pace all fall (3.1-4.5 s); with
  /// 0.5 none falls: bound 1.48 m/s, agreement 0.90; pace 1.51, 0.93; pronk 0.92, 0.81.
  /// At 3 and 3.5 Hz no trajectory duty of 0.5, 0.6, 0.7 carries pronk and pace at 1.5 m/s.
  std::array<float, kNumGaits> min_trajectory_duty{{0.7f, 0.0f, 0.7f, 0.7f}};
  float long_stance_full_hz = 3.0f;
  float long_stance_off_hz = 4.0f;
  float gait_transition_rate = 2.0f;  // cycles/s the phase offsets slide at a gait switch (0: jump)
  float startup_s = 0.5f;           // swing height ramps up from 0 over this time after reset
  float max_stride_m = 0.32f;       // longest stance sweep |v| T_stance (0: no cap)
  float max_accel_mps2 = 0.5f;      // the velocity command is followed at most this fast (0: off)
  ContactMode contact_mode = ContactMode::Tanh;
  float contact_smoothness = kDefaultContactSmoothness;
  float estimator_tau_s = 0.05f;
  /// Load floor of the odometry, N (0: the schedule alone). The schedule's stance window is
  /// not where a learned policy's feet are: with the policy of weights/ (trot 1.0 m/s, 3 Hz,
  /// mu 1.0) feet inside the window are in the air often enough that the odometry reads
  /// 1.17 - 1.20 m/s for 0.95 - 0.99 and misses the body's lateral drift. With F0 > 0 each
  /// foot also counts with its load above F0, from the joint torques (StateEstimator::update).
  /// 20 N, for the position hold alone (odometry_load_hold_only), as the shipped policy was
  /// trained in its last stage.
  float odometry_load_floor_n = 20.0f;
  /// With odometry_load_floor_n > 0: the loads weigh only the position hold's odometry
  /// (StateEstimator::hold_velocity()); the loops here and the estimator input keep the
  /// schedule's. A policy trained with the floor on the loops falls backward on ice (the loops
  /// close on a different odometry than the one its residual learned); with the floor on the
  /// hold alone it does not. false: the floor weighs every use of the odometry.
  bool odometry_load_hold_only = true;
};

/// Stance fraction of the foot trajectories for a commanded gait, duty and frequency (step 5).
float trajectory_duty(const ReferenceGains& gains, Gait gait, float duty, float freq_hz) noexcept;

class ReferenceGait {
 public:
  explicit ReferenceGait(const RobotDescription& robot = kGo1,
                         const ReferenceGains& gains = ReferenceGains{}) noexcept;

  void reset() noexcept;

  /// Advance by dt_s and recompute everything (steps 1-7 above). weigh_loads false, with the
  /// load floor on the hold's odometry alone: this update skips the joint torques and weighs
  /// the hold's odometry with the feet's loads of the last update (PolicyCore reads the loads
  /// in the control ticks, not in the policy tick, the loop's longest). heading_rate_rad_s:
  /// this period's HeadingRate reading where the caller has taken it (PolicyCore, whose
  /// heading hold reads the same); nullptr: the gait reads its own.
  void update(const Sensors& sensors, const Commands& commands, float dt_s, bool weigh_loads = true,
              const float* heading_rate_rad_s = nullptr) noexcept;

  /// The position targets the joints were last sent (q_ref() plus a policy's residual), for
  /// the joint torques the next update() reads the feet's loads from (odometry_load_floor_n > 0).
  /// update() resets them to q_ref(); a caller that sends other targets sets them after it.
  void set_sent_q_des(const JointVec& q_des) noexcept { q_des_sent_ = q_des; }

  const JointVec& q_ref() const noexcept { return q_ref_; }
  const JointVec& tau_ff() const noexcept { return tau_ff_; }
  /// Joint velocities that move the feet along their targets (0 when disabled).
  const JointVec& qd_ref() const noexcept { return qd_ref_; }
  const GaitClock& clock() const noexcept { return clock_; }
  const LegVec& desired_contact() const noexcept { return contact_; }
  /// Binary stance flags of the last update (phi < trajectory duty, step 5).
  const std::array<bool, kNumLegs>& in_stance() const noexcept { return stance_; }
  const StateEstimate& state() const noexcept { return estimator_.estimate(); }
  const StateEstimator& state_estimator() const noexcept { return estimator_; }
  /// Starts a new window of the state estimator's foot spread (StateEstimator::window_spread).
  void restart_spread_window() noexcept { estimator_.restart_window(); }
  /// Velocity correction currently added to the command (integral term), m/s.
  Vec2f velocity_correction() const noexcept { return v_integral_; }
  /// Heading error the yaw correction works on, rad.
  float heading_error_rad() const noexcept { return heading_cmd_rad_ - heading_est_rad_; }
  /// Foot targets of the last update, yaw-aligned frame and base frame, m.
  const std::array<Vec3, kNumLegs>& foot_target_yaw() const noexcept { return target_yaw_; }
  const std::array<Vec3, kNumLegs>& foot_target_base() const noexcept { return target_base_; }
  const ContactSchedule& schedule() const noexcept { return schedule_; }
  const ReferenceGains& gains() const noexcept { return gains_; }
  const RobotDescription& robot() const noexcept { return *robot_; }

  /// Nominal stance point of a leg for the current gait (yaw-aligned frame, x y), m.
  Vec2f stance_point(int leg, Gait gait) const noexcept;
  /// Raibert foothold (without the velocity feedback) for the commands of the last update:
  /// where a swing foot is sent; what the trainer's touchdown-deviation penalty compares with.
  const std::array<Vec2f, kNumLegs>& commanded_foothold_xy() const noexcept { return foothold_xy_; }

  /// Writes q_des = q_ref, qd_des = qd_ref, the PD gains and tau_ff into `out`.
  void actuation(Actuation& out) const noexcept;

 private:
  const RobotDescription* robot_;
  ReferenceGains gains_;
  LegKinematics kin_;
  ContactSchedule schedule_;
  StateEstimator estimator_;
  GaitClock clock_;
  JointVec q_ref_{};
  JointVec tau_ff_{};
  JointVec qd_ref_{};
  JointVec q_des_sent_{};
  LegVec contact_{};
  std::array<bool, kNumLegs> stance_{};
  std::array<Vec3, kNumLegs> target_yaw_{};
  std::array<Vec3, kNumLegs> target_base_{};
  std::array<Vec3, kNumLegs> touchdown_pos_{};  // latched at swing -> stance
  std::array<Vec3, kNumLegs> liftoff_pos_{};    // latched at stance -> swing
  LegVec liftoff_phase_{};                       // phase at lift-off (swing runs to phi = 1)
  LegVec stance_time_s_{};                       // time since touchdown
  std::array<Vec2f, kNumLegs> swing_target_xy_{};  // rate-limited Raibert foothold
  std::array<bool, kNumLegs> swing_target_init_{};
  std::array<Vec2f, kNumLegs> foothold_xy_{};
  float time_s_ = 0.0f;
  Vec2f v_integral_{0.0f, 0.0f};  // m/s added to the commanded velocity
  Vec2f v_ramped_{0.0f, 0.0f};    // rate-limited velocity command
  bool stride_capped_ = false;
  HeadingRate heading_rate_;       // read when the caller does not give the rate
  float heading_est_rad_ = 0.0f;  // integrated heading rate (HeadingRate)
  float heading_cmd_rad_ = 0.0f;  // integrated commanded yaw rate
  bool first_update_ = true;
};

/// The reference gait alone, at the control rate (200 Hz): no network.
class ReferenceController final : public Controller {
 public:
  explicit ReferenceController(const RobotDescription& robot = kGo1) noexcept
      : ReferenceController(robot, ReferenceGains{}) {}
  ReferenceController(const RobotDescription& robot, const ReferenceGains& gains) noexcept
      : gait_(robot, gains) {}

  void reset() noexcept override;
  void step(const Sensors& sensors, const Commands& commands, Actuation& out) noexcept override;
  const Telemetry& telemetry() const noexcept override { return telemetry_; }

  /// One control period of the reference gait: advances it by Rates::kControlDt and returns
  /// the joint targets (what step() sends as q_des).
  void reference_targets(const Sensors& sensors, const Commands& commands,
                         JointVec& q_ref) noexcept;

  const ReferenceGait& gait() const noexcept { return gait_; }

 private:
  ReferenceGait gait_;
  Telemetry telemetry_{};
  std::uint32_t steps_ = 0;
};

}  // namespace quadfx::fw
