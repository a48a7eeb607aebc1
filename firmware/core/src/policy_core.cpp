#include "quadfx/fw/policy_core.hpp"

#include <cmath>

#include "quadfx/fw/fastmath.hpp"
#include "quadfx/fw/joint_lanes.hpp"

namespace quadfx::fw {

PolicyCore::PolicyCore(const RobotDescription& robot, const PolicyConfig& config) noexcept
    : robot_(&robot), config_(config), reference_(robot, config.reference) {
  reset();
}

void PolicyCore::reset() noexcept {
  reference_.reset();
  last_action_.fill(0.0f);
  q_des_ = robot_->default_q_rad;
  substeps_ = 0;
  shaped_v_ = Vec2f{0.0f, 0.0f};
  heading_error_ = 0.0f;
  held_wz_ = 0.0f;
  heading_rate_.reset();
  position_error_ = Vec2f{0.0f, 0.0f};
  held_v_ = Vec2f{0.0f, 0.0f};
  telemetry_ = Telemetry{};
}

Commands PolicyCore::shaped(const Commands& commands) const noexcept {
  Commands c = commands;
  if (config_.command_accel_mps2 > 0.0f) {
    c.vx_mps = shaped_v_.x;
    c.vy_mps = shaped_v_.y;
  }
  if (config_.position_gain > 0.0f) {
    c.vx_mps = finite_or(c.vx_mps, 0.0f) + held_v_.x;
    c.vy_mps = finite_or(c.vy_mps, 0.0f) + held_v_.y;
  }
  if (config_.heading_gain > 0.0f) c.wz_rad_s = held_wz_;
  return c;
}

void PolicyCore::estimator_input(const Sensors& sensors, const Commands& commands,
                                 float input[kEstimatorInputSize]) const noexcept {
  const ObservationContext ctx{&last_action_, &reference_.clock().foot_phase(),
                               &reference_.desired_contact(), &reference_.state_estimator(), &q_des_};
  build_estimator_input(*robot_, sensors, shaped(commands), ctx, input);
}

namespace {

// sin and cos of a heading error (|x| <= heading_error_max_rad, 0.5 rad by default) to 3rd and
// 4th order: within 3e-4 at 0.5 rad, and a quarter of sin_cos's instructions.
void small_sin_cos(float x, float& s, float& c) noexcept {
  const float x2 = x * x;
  s = x * (1.0f - x2 * (1.0f / 6.0f));
  c = 1.0f - 0.5f * x2 * (1.0f - x2 * (1.0f / 12.0f));
}

}  // namespace

float PolicyCore::integrate_heading(const Sensors& sensors, const Commands& raw, float dt_s) noexcept {
  // Every control period (prepare() and control_step()), so the gait's yaw oscillation, which
  // one sample per policy period aliases into a bias, is integrated whole. Kept with the hold
  // off too (the trainer's heading reward reads it).
  const float yaw_rate = heading_rate_.update(sensors);
  if (!std::isfinite(yaw_rate)) return yaw_rate;
  const float lim = config_.heading_error_max_rad;
  heading_error_ = clampf(heading_error_ + (finite_or(raw.wz_rad_s, 0.0f) - yaw_rate) * dt_s, -lim, lim);
  return yaw_rate;
}

void PolicyCore::integrate_position(const Commands& raw, float dt_s, float s, float c) noexcept {
  // In the commanded path's frame (heading psi_ref, the caller's yaw rate integrated): the
  // caller's velocity (rate-limited as the policy sees it, without the hold's correction)
  // against the odometry of this period's state estimate turned from the body's heading psi by
  // psi - psi_ref = -heading_error_, so a body that points off the path and walks straight on
  // drifts off it in this error too. The frame turns at the commanded rate, so the error turns
  // the other way (first order in the step's angle).
  const Vec2f v_cmd = config_.command_accel_mps2 > 0.0f ? shaped_v_
                                                        : Vec2f{finite_or(raw.vx_mps, 0.0f), finite_or(raw.vy_mps, 0.0f)};
  const Vec3& v_odo = reference_.state_estimator().hold_velocity();
  const float vx_path = c * v_odo.x() + s * v_odo.y();
  const float vy_path = c * v_odo.y() - s * v_odo.x();
  const float a = finite_or(raw.wz_rad_s, 0.0f) * dt_s;
  const float ex = position_error_.x + a * position_error_.y + (v_cmd.x - vx_path) * dt_s;
  const float ey = position_error_.y - a * position_error_.x + (v_cmd.y - vy_path) * dt_s;
  if (!std::isfinite(ex) || !std::isfinite(ey)) return;
  const float lim = config_.position_error_max_m;
  position_error_ = Vec2f{clampf(ex, -lim, lim), clampf(ey, -lim, lim)};
}

void PolicyCore::prepare(const Sensors& sensors, const Commands& raw,
                         float obs[kPolicyObsSize]) noexcept {
  // Velocity command shaping, once per policy period. A non-finite command leaves the shaped
  // one where it was (on the board the Supervisor has already replaced it).
  if (config_.command_accel_mps2 > 0.0f) {
    const float dv = config_.command_accel_mps2 * Rates::kPolicyDt;
    auto follow = [dv](float& v, float target) noexcept {
      if (!std::isfinite(target)) return;
      const float e = target - v;
      v = e > dv ? v + dv : (e < -dv ? v - dv : target);
    };
    follow(shaped_v_.x, raw.vx_mps);
    follow(shaped_v_.y, raw.vy_mps);
  }
  // One policy period in all: whatever control_step() already advanced, the rest here (so a
  // caller that never calls control_step() gets the 50 Hz behaviour whatever the flag says).
  float dt = Rates::kPolicyDt - static_cast<float>(substeps_) * Rates::kControlDt;
  if (dt < Rates::kControlDt) dt = Rates::kControlDt;
  // With control_step() between policy steps, the feet's loads for the position hold's
  // odometry are read from the joint torques there and not here (the policy tick, which runs
  // the networks, is the loop's longest): this update weighs the feet with the loads of the
  // control period before.
  const bool weigh_loads = substeps_ == 0;
  substeps_ = 0;
  const float heading_rate = integrate_heading(sensors, raw, dt);
  if (config_.heading_gain > 0.0f) {
    const float wmax = config_.heading_wz_max_rad_s;
    held_wz_ = clampf(finite_or(raw.wz_rad_s, 0.0f) + config_.heading_gain * heading_error_, -wmax, wmax);
  }
  // sin and cos of the heading error, for the position hold here and after the update below.
  float s = 0.0f, c = 1.0f;
  if (config_.position_gain > 0.0f) {
    const float vmax = config_.position_v_max_mps;
    // The correction in the path frame, turned into the body's (by heading_error_).
    small_sin_cos(heading_error_, s, c);
    const float dx = clampf(config_.position_gain * position_error_.x, -config_.position_v_max_along_mps,
                            config_.position_v_max_along_mps);
    const float dy = config_.position_gain * position_error_.y;
    held_v_ = Vec2f{clampf(c * dx - s * dy, -vmax, vmax), clampf(s * dx + c * dy, -vmax, vmax)};
  }
  const Commands commands = shaped(raw);
  // The estimator input of the next policy step averages the foot spread from here on (it
  // is built before prepare(): see estimator_input()).
  reference_.restart_spread_window();
  reference_.update(sensors, commands, dt, weigh_loads, &heading_rate);
  if (config_.position_gain > 0.0f) integrate_position(raw, dt, s, c);
  const ObservationContext ctx{&last_action_, &reference_.clock().foot_phase(),
                               &reference_.desired_contact(), nullptr, nullptr};
  build_policy_observation(*robot_, sensors, commands, ctx, obs);
  telemetry_.foot_phase = reference_.clock().foot_phase();
  telemetry_.desired_contact = reference_.desired_contact();
  telemetry_.com_height_offset_m = commands.com_height_offset_m;
  record_odometry();
  ++telemetry_.policy_steps;
}

void PolicyCore::apply(const float action[kActionSize], Actuation& out) noexcept {
  const float clip = config_.action_clip;
#if QUADFX_FW_MVE
  // Helium: the whole action inside the clip range (the common case; vcmpge fails a NaN) is
  // kept as it is, four joints per instruction.
  static_assert(kActionSize == 12, "the action as three vectors");
  const float32x4_t hi = vdupq_n_f32(clip), lo = vnegq_f32(hi);
  const float32x4_t a0 = lanes::load(action), a1 = lanes::load(action + 4), a2 = lanes::load(action + 8);
  const mve_pred16_t inside = lanes::within(a2, lo, hi, lanes::within(a1, lo, hi, lanes::within(a0, lo, hi)));
  if (inside == 0xFFFF) {
    lanes::store(&last_action_[0], a0);
    lanes::store(&last_action_[4], a1);
    lanes::store(&last_action_[8], a2);
    compose(out);
    return;
  }
#endif
  for (unsigned j = 0; j < static_cast<unsigned>(kNumJoints); ++j) {
    const float a = action[j];
    // Inside the clip range (NaN fails both comparisons) the action is kept as it is; the
    // rest, rare, is clipped, and a non-finite action counts as zero.
    if (a >= -clip && a <= clip) {
      last_action_[j] = a;
    } else {
      last_action_[j] = !std::isfinite(a) ? 0.0f : (a < -clip ? -clip : clip);
    }
  }
  compose(out);
}

void PolicyCore::control_step(const Sensors& sensors, const Commands& commands,
                              Actuation& out) noexcept {
  const float heading_rate = integrate_heading(sensors, commands, Rates::kControlDt);
  reference_.update(sensors, shaped(commands), Rates::kControlDt, true, &heading_rate);
  if (config_.position_gain > 0.0f) {
    float s = 0.0f, c = 1.0f;
    small_sin_cos(heading_error_, s, c);
    integrate_position(commands, Rates::kControlDt, s, c);
  }
  ++substeps_;
  telemetry_.foot_phase = reference_.clock().foot_phase();
  telemetry_.desired_contact = reference_.desired_contact();
  record_odometry();
  compose(out);
}

void PolicyCore::record_odometry() noexcept {
  const Vec3& v = reference_.state_estimator().estimate().v_yaw_mps;
  telemetry_.odometry_v_mps = {v.x(), v.y()};
}

void PolicyCore::compose(Actuation& out) noexcept {
  reference_.actuation(out);
#if QUADFX_FW_MVE
  // Helium: q_ref + scale a as one fused multiply-add per lane, as the compiler contracts the
  // scalar loop (#else) on this core (VFMA), then the joint range: the same bits (target test).
#pragma GCC unroll 1
  for (unsigned g = 0; g < 3; ++g) {
    const lanes::JointLimitLanes lim(*robot_, g);
    const float32x4_t q = vfmaq_n_f32(lanes::load(&reference_.q_ref()[4 * g]), lanes::load(&last_action_[4 * g]),
                                      config_.action_scale_rad);
    lanes::store(&q_des_[4 * g], lanes::clamp(q, lim.q_min, lim.q_max));
  }
#else
  for (unsigned j = 0; j < static_cast<unsigned>(kNumJoints); ++j) {
    const auto& lim = robot_->limits[j % static_cast<unsigned>(kJointsPerLeg)];
    float q = reference_.q_ref()[j] + config_.action_scale_rad * last_action_[j];
    q = q < lim.q_min_rad ? lim.q_min_rad : (q > lim.q_max_rad ? lim.q_max_rad : q);
    q_des_[j] = q;
  }
#endif
  if (config_.reference.odometry_load_floor_n > 0.0f) reference_.set_sent_q_des(q_des_);
  out.q_des_rad = q_des_;
}

}  // namespace quadfx::fw
