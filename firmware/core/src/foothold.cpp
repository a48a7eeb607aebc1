#include "quadfx/fw/foothold.hpp"

namespace quadfx::fw {

Vec2f nominal_stance_point(const RobotDescription& robot, int leg) noexcept {
  return Vec2f{leg_front(leg) * robot.hip_offset_x_m,
               leg_side(leg) * (robot.hip_offset_y_m + robot.thigh_offset_y_m)};
}

Vec2f commanded_foothold(Vec2f r, const FootholdCommand& cmd) noexcept {
  const float half = 0.5f * cmd.stance_time_s;
  return Vec2f{r.x + (cmd.vx_mps - cmd.wz_rad_s * r.y) * half,
               r.y + (cmd.vy_mps + cmd.wz_rad_s * r.x) * half};
}

Vec2f commanded_foothold(const RobotDescription& robot, int leg, const FootholdCommand& cmd,
                         Vec2f v_meas_mps, float k_v_s) noexcept {
  const Vec2f r = nominal_stance_point(robot, leg);
  const float vhx = cmd.vx_mps - cmd.wz_rad_s * r.y;
  const float vhy = cmd.vy_mps + cmd.wz_rad_s * r.x;
  const float half = 0.5f * cmd.stance_time_s;
  return Vec2f{r.x + vhx * half + k_v_s * (v_meas_mps.x - cmd.vx_mps),
               r.y + vhy * half + k_v_s * (v_meas_mps.y - cmd.vy_mps)};
}

}  // namespace quadfx::fw
