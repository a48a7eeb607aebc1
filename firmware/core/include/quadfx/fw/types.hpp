// The controller's contract with the world: what it reads, what it is told, what it writes.
//
// These structs are the only data that crosses between the controller and a "bridge": the
// Bullet simulator on the host, the serial link in host-in-the-loop, or a real robot's
// drivers on a board. Ground truth (base velocity, foot positions, contact forces) is never
// here: the controller sees what a board would see.
#pragma once

#include <array>
#include <cstdint>

#include "quadfx/fw/robot.hpp"

namespace quadfx::fw {

/// Fixed rates. step() runs at kControlHz; the networks run every kDecimation-th step.
struct Rates {
  static constexpr int kControlHz = 200;
  static constexpr int kPolicyHz = 50;
  static constexpr int kDecimation = kControlHz / kPolicyHz;
  static constexpr float kControlDt = 1.0f / static_cast<float>(kControlHz);
  static constexpr float kPolicyDt = 1.0f / static_cast<float>(kPolicyHz);
};
static_assert(Rates::kControlHz % Rates::kPolicyHz == 0, "policy rate must divide control rate");

using JointVec = std::array<float, kNumJoints>;
using LegVec = std::array<float, kNumLegs>;

/// Gaits of the paper's Table 1 (phase offsets in gait.hpp).
enum class Gait : std::uint8_t { Pronk = 0, Trot = 1, Pace = 2, Bound = 3 };
inline constexpr int kNumGaits = 4;

/// Proprioception as the board sees it, in SI units.
struct Sensors {
  std::array<float, 3> projected_gravity{0.0f, 0.0f, -1.0f};  // unit gravity in the base frame
  std::array<float, 3> omega_body_rad_s{};                     // IMU angular velocity, base frame
  JointVec q_rad{};
  JointVec qd_rad_s{};
};

/// What the operator (joystick, script, scenario) asks for.
struct Commands {
  float vx_mps = 0.0f;                // forward velocity, yaw-aligned frame
  float vy_mps = 0.0f;                // lateral velocity
  float wz_rad_s = 0.0f;              // yaw rate
  Gait gait = Gait::Trot;
  float freq_hz = 2.0f;               // gait frequency, 1.5 .. 4
  float duty = 0.5f;                  // stance fraction of the cycle
  float com_height_offset_m = 0.0f;   // offset from the nominal base height (adaptive overrides)
  float swing_height_m = 0.08f;       // swing apex above the ground
  float pitch_rad = 0.0f;             // commanded body pitch
};

/// Per-joint motor command, applied by the motor driver (or the simulator) at its own rate as
///   tau = kp * (q_des - q) + kd * (qd_des - qd) + tau_ff, clamped to the joint's torque limit.
struct Actuation {
  JointVec q_des_rad{};
  JointVec qd_des_rad_s{};
  JointVec kp_nm_rad{};
  JointVec kd_nm_s_rad{};
  JointVec tau_ff_nm{};
};

/// What the controller decided, for logging and metrics (never fed back into it).
struct Telemetry {
  LegVec foot_phase{};               // per-foot phase in [0, 1)
  LegVec desired_contact{};          // contact schedule value C in [0, 1]
  float com_height_offset_m = 0.0f;  // CoM height offset actually commanded
  float friction_estimate = 0.0f;    // decision layer's estimate (0 when not estimated)
  /// The reference gait's leg odometry: planar base velocity, yaw-aligned frame, filtered
  /// (state_estimator.hpp), m/s. Not a measurement of the ground truth: see
  /// docs/decisions/position-hold.md for how far it is off under the learned gait.
  std::array<float, 2> odometry_v_mps{};
  std::uint32_t policy_steps = 0;
};

/// Interface every controller implements (reference, policy, adaptive, ...).
///
/// No virtual destructor on purpose: a virtual destructor makes the compiler emit a deleting
/// destructor that references operator delete, which the firmware link forbids. Controllers
/// are owned statically and never deleted through this interface.
class Controller {
 public:
  /// Bring the controller to its initial state (gait clock, filters, network state).
  virtual void reset() noexcept = 0;
  /// One control period (Rates::kControlDt). Never fails; always writes every field of out.
  virtual void step(const Sensors& sensors, const Commands& commands, Actuation& out) noexcept = 0;
  virtual const Telemetry& telemetry() const noexcept = 0;

 protected:
  Controller() = default;
  ~Controller() = default;
  Controller(const Controller&) = default;
  Controller& operator=(const Controller&) = default;
};

}  // namespace quadfx::fw
