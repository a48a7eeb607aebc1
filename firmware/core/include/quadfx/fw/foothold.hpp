// Commanded foothold (Raibert heuristic), in the yaw-aligned frame of the base.
//
// The yaw-aligned frame has its origin at the trunk origin, z up (gravity aligned) and x the
// heading of the base projected on the ground. For leg i with nominal stance point
// r_i = (f * hip_offset_x, s * (hip_offset_y + thigh_offset_y)) (the hip's ground projection,
// moved out by the thigh offset so that the leg stands vertical at zero abduction):
//
//   v_hip  = (vx - wz * r_y,  vy + wz * r_x)                commanded velocity of that hip
//   p_cmd  = r_i + v_hip * T_stance / 2 + k_v * (v_meas - v_cmd)      (x, y only)
//
// T_stance = duty / freq. The feedback term (k_v, default 0) uses the measured/estimated body
// velocity; the trainer's touchdown-deviation penalty uses k_v = 0, the reference controller
// uses its own gain.
#pragma once

#include "quadfx/fw/robot.hpp"

namespace quadfx::fw {

struct Vec2f {
  float x, y;
};

struct FootholdCommand {
  float vx_mps = 0.0f;
  float vy_mps = 0.0f;
  float wz_rad_s = 0.0f;
  float stance_time_s = 0.25f;
};

/// Nominal stance point of a leg (x, y) in the yaw-aligned base frame.
Vec2f nominal_stance_point(const RobotDescription& robot, int leg) noexcept;

/// Raibert foothold about an explicit nominal stance point r (no feedback).
Vec2f commanded_foothold(Vec2f nominal, const FootholdCommand& cmd) noexcept;

/// Raibert foothold with optional velocity feedback. v_meas is the measured planar velocity
/// of the base in the yaw-aligned frame (ignored when k_v_s is 0).
Vec2f commanded_foothold(const RobotDescription& robot, int leg, const FootholdCommand& cmd,
                         Vec2f v_meas_mps = {0.0f, 0.0f}, float k_v_s = 0.0f) noexcept;

}  // namespace quadfx::fw
