// The rate of the base's heading from the IMU, for the heading loops of the reference gait
// and of the policy's heading hold: one reading for both.
#pragma once

#include <array>
#include <cmath>

#include "quadfx/fw/types.hpp"

namespace quadfx::fw {

/// psi_dot of the base's ZYX Euler yaw (the direction it points) from one IMU sample and the
/// gravity of the sample before.
///
/// psi_dot = (w_y sin(phi) + w_z cos(phi)) / cos(theta), and for the unit projected gravity g
/// sin(phi) cos(theta) = -g_y and cos(phi) cos(theta) = -g_z, so psi_dot = -(w_y g_y + w_z g_z)
/// / (g_y^2 + g_z^2) |g|, the same for any length of g. The rate about the world vertical
/// (-w . g) differs from it by phi_dot sin(theta), which a trot's roll and pitch, oscillating out
/// of phase, turn into a steady turn of the heading the vertical rate does not see (trot
/// 1.0 m/s, mu 1.0: 0.25 rad in 12 s).
///
/// g is the attitude halfway through the period the sampled rate turned the body over: the
/// mean (here the sum) of this sample's gravity and the last one's. With this sample's alone
/// the rectangle rule's error, dt/2 times products of roll and pitch rates, adds up where they
/// are correlated, as a trot's diagonal pairs make them: trot 2.0 m/s on mu 1.0 read its
/// heading 4 degrees off in 18 s, and a position hold on that heading walked the robot 1 m
/// sideways. Past 60 degrees of pitch, where Euler yaw is near its singularity, the rate about
/// the vertical; with no usable gravity, w_z.
class HeadingRate {
 public:
  /// The next sample is read alone (as after power-up).
  void reset() noexcept { gravity_before_ = {0.0f, 0.0f, 0.0f}; }

  /// The heading rate over the period that ends with `sensors`, rad/s (NaN in, NaN out).
  float update(const Sensors& sensors) noexcept {
    const auto& w = sensors.omega_body_rad_s;
    const auto& gs = sensors.projected_gravity;
    const float g0 = gs[0] + gravity_before_[0];
    const float g1 = gs[1] + gravity_before_[1];
    const float g2 = gs[2] + gravity_before_[2];
    gravity_before_ = gs;
    const float cos_sq_pitch = g1 * g1 + g2 * g2;
    const float g_sq = g0 * g0 + cos_sq_pitch;
    if (g_sq > 0.25f && cos_sq_pitch > 0.25f * g_sq) return -(w[1] * g1 + w[2] * g2) / cos_sq_pitch * std::sqrt(g_sq);
    return g_sq > 0.25f ? -(w[0] * g0 + w[1] * g1 + w[2] * g2) / std::sqrt(g_sq) : w[2];
  }

 private:
  std::array<float, 3> gravity_before_{};  // zero: no sample yet
};

}  // namespace quadfx::fw
