// Safety supervisor: what the board checks around the controller, every control period.
//
//   sensor frame -> check_sensors (NaN / infinity / out of range -> reject the whole frame)
//                -> clamp_commands (each field to the robot's command range; an unknown gait
//                   or a NaN command is replaced by the default)
//   controller.step
//                -> clamp_actuation (non-finite output -> fault; q_des to the joint range;
//                   gains to [0, max]; tau_ff and the PD torque predicted at the measured
//                   state to the joint's torque limit, by moving q_des)
//
// The watchdog (no valid sensor frame for two periods -> damping) lives in ControlLoop; the
// damping output is damping_actuation(). Counts are per event: a clamped field, a clamped
// joint, a rejected frame.
#pragma once

#include <cstdint>

#include "quadfx/fw/robot.hpp"
#include "quadfx/fw/types.hpp"

namespace quadfx::app {

/// Operator command ranges: the paper's Table 2, plus duty and pitch (not in the table).
struct CommandLimits {
  float vx_min_mps = -3.0f, vx_max_mps = 3.0f;
  float vy_min_mps = -1.0f, vy_max_mps = 1.0f;
  float wz_min_rad_s = -1.0f, wz_max_rad_s = 1.0f;
  float freq_min_hz = 1.5f, freq_max_hz = 4.0f;
  float duty_min = 0.2f, duty_max = 0.8f;
  float com_offset_min_m = -0.45f, com_offset_max_m = 0.10f;
  float swing_min_m = 0.03f, swing_max_m = 0.30f;
  float pitch_min_rad = -0.4f, pitch_max_rad = 0.4f;
};

struct SafetyConfig {
  CommandLimits commands{};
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

  const SafetyConfig& config() const noexcept { return config_; }
  const fw::RobotDescription& robot() const noexcept { return *robot_; }

 private:
  SensorCheck check_sensors_in_order(const fw::Sensors& s) const noexcept;
  const fw::RobotDescription* robot_;
  SafetyConfig config_;
};

}  // namespace quadfx::app
