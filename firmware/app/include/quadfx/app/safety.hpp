// Safety supervisor: what the board checks around the controller, every control period.
//
//   sensor frame -> check_sensors (NaN / infinity / out of range -> reject the whole frame)
//                -> clamp_commands (each field to the robot's command range; an unknown gait
//                   or a NaN command is replaced by the default)
//   controller.step
//                -> clamp_actuation (non-finite output -> fault; q_des to the joint range;
//                   gains to [0, max]; the PD torque bound over the next period at the measured
//                   state, quadfx/fw/pd.hpp, to the joint's torque limit: by moving qd_des
//                   towards qd, then q_des towards q, lowering kd / kp only where a target
//                   cannot move far enough)
//
// The watchdog and the failsafe ladder (hold, stance, damping) live in ControlLoop; the
// damping output is damping_actuation(). Every output of the loop goes through
// clamp_actuation, so check_actuation() holds for it whatever the controller or the sensors say. Counts are per event: a clamped field, a clamped
// joint, a rejected frame.
#pragma once

#include <cstdint>

#include "quadfx/fw/command_limits.hpp"
#include "quadfx/fw/pd.hpp"
#include "quadfx/fw/robot.hpp"
#include "quadfx/fw/types.hpp"

namespace quadfx::app {

/// Operator command ranges: the one table in firmware/core (quadfx/fw/command_limits.hpp).
using CommandLimits = fw::CommandTable;

struct SafetyConfig {
  CommandLimits commands = fw::kCommandLimits;
  /// Sensor plausibility: a joint angle beyond its limit by more than this is a bad reading.
  float q_margin_rad = 0.35f;
  /// |qd| above this multiple of the joint's speed limit is a bad reading.
  float qd_limit_factor = 3.0f;
  float omega_max_rad_s = 30.0f;
  /// Projected gravity must be a unit vector within this tolerance on its norm.
  float gravity_norm_tolerance = 0.2f;
  /// Largest gains the controller may command.
  float kp_max_nm_rad = 100.0f;
  float kd_max_nm_s_rad = 10.0f;
  /// Damping mode: kp 0, this kd, zero velocity and torque targets. 0.5 (the walking kd) kept
  /// the robot upright best through 10% frame loss in HIL (2 falls in 24 seeded 20 s runs,
  /// against 5 in 12 at kd 2 with a 2-frame recovery and 8 in 12 at kd 5): brief damping
  /// episodes are survived by letting the legs move, not by braking them.
  float damping_kd_nm_s_rad = 0.5f;
  /// Consecutive periods without a valid sensor frame before damping (1 less: hold).
  int missed_periods_to_damping = 2;
  /// In hold, step the controller on the last valid frame (else repeat the last output).
  bool step_on_hold = true;
  /// Consecutive valid periods needed to leave damping (or boot).
  int valid_periods_to_run = 1;
  /// Leaving damping after at least this many missed periods resets the controller (gait
  /// clock, network state); a shorter outage resumes it where it paused.
  int reset_after_missed_periods = 50;

  // ---- actuation limits (clamp_actuation): for every joint, the PD torque bound over one
  // control period (fw::pd_torque_bound, quadfx/fw/pd.hpp) at the measured state stays within
  // tau_max * (1 - torque_margin); q_des in the joint range, |qd_des| <= the speed limit,
  // 0 <= kp <= kp_max, 0 <= kd <= kd_max, |tau_ff| <= tau_max.
  float period_s = fw::Rates::kControlDt;
  /// Relative margin below the torque limit that absorbs the rounding of the adjustment.
  float torque_margin = 1e-4f;

  // ---- failsafe ladder (ControlLoop): Hold -> Stance -> Damping, see firmware/app/README.md.
  /// Missed periods (in all) up to which the board holds a stance; beyond: damping. 0: no
  /// stance rung (damping right after hold, as a pure damping supervisor).
  int stance_max_periods = 200;  // 1.0 s
  /// Swing legs are brought to the standing pose over stance_blend_s; the legs in stance keep
  /// their target and follow over stance_support_blend_s (slower: they carry the body).
  float stance_blend_s = 0.15f;
  float stance_support_blend_s = 0.4f;
  /// Gains of the stance and the time over which they (and qd_des, tau_ff -> 0) are ramped
  /// from the last command.
  float stance_kp_nm_rad = 40.0f;
  float stance_kd_nm_s_rad = 3.0f;
  float stance_ramp_s = 0.10f;
  /// A leg whose desired contact was at least this at the last step counts as in stance.
  float stance_contact_threshold = 0.5f;
  /// Falling: when the last valid frame shows more tilt than this, or a roll/pitch rate above
  /// fall_rate_rad_s, an outage goes straight to damping (holding a pose does not help).
  float fall_tilt_rad = 0.7f;
  float fall_rate_rad_s = 15.0f;
  /// Back in Run after stance or damping, the output is blended from the last failsafe output
  /// to the controller's over as many periods as the outage lasted, at most this many (0:
  /// switch at once).
  int recovery_blend_periods = 40;
};

/// One joint's excess over the actuation limits (all 0 when within them).
struct LimitViolation {
  int joint = -1;            // first violating joint, -1: none
  float torque_excess = 0;   // pd_torque_bound - tau_max, Nm (> 0: over the limit)
  bool non_finite = false;   // a NaN / infinity in the actuation
  bool target_out = false;   // q_des outside the joint range or |qd_des| above the speed limit
  bool gain_out = false;     // kp or kd outside [0, max], |tau_ff| above tau_max
  explicit operator bool() const noexcept { return joint >= 0; }
};

enum class SensorCheck : std::uint8_t { Ok = 0, NotFinite, OutOfRange };

/// Counts of one clamp pass.
struct ClampCounts {
  std::uint32_t clamped = 0;   // fields/joints limited
  std::uint32_t replaced = 0;  // fields replaced by a default (commands) / fault (actuation)
  std::uint32_t position = 0;  // joints whose q_des was moved into the joint range
};

class Supervisor {
 public:
  explicit Supervisor(const fw::RobotDescription& robot, const SafetyConfig& config = SafetyConfig{}) noexcept
      : robot_(&robot), config_(config) {}

  SensorCheck check_sensors(const fw::Sensors& s) const noexcept;

  /// Clamps `c` in place. `gait_raw` is the gait byte as received (>= kNumGaits: unknown).
  ClampCounts clamp_commands(fw::Commands& c, std::uint8_t gait_raw) const noexcept;

  /// Limits `a` in place for the measured state `s`. replaced != 0 means the controller
  /// produced a non-finite value: the caller must not use `a` (it is set to damping).
  ClampCounts clamp_actuation(const fw::Sensors& s, fw::Actuation& a) const noexcept;

  /// kp 0, kd damping, q_des at `q_rad` (unused with kp 0), qd_des 0, tau_ff 0.
  void damping_actuation(const fw::JointVec& q_rad, fw::Actuation& a) const noexcept;

  /// The invariant clamp_actuation establishes, checked independently: the first joint of `a`
  /// outside the limits at the state `s` (for tests, the fuzz harness and the target tests).
  LimitViolation check_actuation(const fw::Sensors& s, const fw::Actuation& a) const noexcept;

  /// The joints clamp_actuation's two passes leave as they are, bit u for joint u:
  /// joints_in_range: every field of the joint within its clamp range (a NaN fails);
  /// joints_within_torque_bound: q and qd finite and the PD torque bound over the period
  /// within tau_max * (1 - torque_margin). With `vector` on a Helium (MVE) core, four joints
  /// per instruction (the same IEEE operations: equal bits, tested on the board against the
  /// scalar definition); otherwise joint by joint, as clamp_actuation checks them.
  std::uint32_t joints_in_range(const fw::Actuation& a, bool vector = true) const noexcept;
  std::uint32_t joints_within_torque_bound(const fw::Sensors& s, const fw::Actuation& a,
                                           bool vector = true) const noexcept;

  const SafetyConfig& config() const noexcept { return config_; }
  const fw::RobotDescription& robot() const noexcept { return *robot_; }

 private:
  SensorCheck check_sensors_in_order(const fw::Sensors& s) const noexcept;
  const fw::RobotDescription* robot_;
  SafetyConfig config_;
};

}  // namespace quadfx::app
