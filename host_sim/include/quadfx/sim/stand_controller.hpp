// A minimal controller for the simulator's own tests: PD to the default pose, all feet in
// desired contact. Not a firmware controller; the reference gait controller lives in
// firmware/core. Gains Kp 40 Nm/rad, Kd 1 Nm s/rad: the base holds the nominal height within
// 1 cm for 10 s (tests/sim/test_standing.cpp).
#pragma once

#include "quadfx/fw/robot.hpp"
#include "quadfx/fw/types.hpp"

namespace quadfx::sim {

class StandController final : public fw::Controller {
 public:
  static constexpr float kKp_nm_rad = 40.0f;
  static constexpr float kKd_nm_s_rad = 1.0f;

  explicit StandController(const fw::RobotDescription& robot = fw::kGo1, float kp = kKp_nm_rad,
                           float kd = kKd_nm_s_rad) noexcept
      : robot_(robot), kp_(kp), kd_(kd) {
    reset();
  }
  void reset() noexcept override {
    telemetry_ = fw::Telemetry{};
    telemetry_.desired_contact.fill(1.0f);
  }
  void step(const fw::Sensors&, const fw::Commands&, fw::Actuation& out) noexcept override {
    out.q_des_rad = robot_.default_q_rad;
    out.qd_des_rad_s.fill(0.0f);
    out.kp_nm_rad.fill(kp_);
    out.kd_nm_s_rad.fill(kd_);
    out.tau_ff_nm.fill(0.0f);
    telemetry_.com_height_offset_m = 0.0f;  // holds the default pose whatever is asked
    ++telemetry_.policy_steps;
  }
  const fw::Telemetry& telemetry() const noexcept override { return telemetry_; }

 private:
  fw::RobotDescription robot_;
  float kp_;
  float kd_;
  fw::Telemetry telemetry_{};
};

}  // namespace quadfx::sim
