#include "quadfx/fw/observation.hpp"

#include <cmath>

#include "quadfx/fw/fastmath.hpp"
#include "quadfx/fw/joint_lanes.hpp"

namespace quadfx::fw {

namespace {

/// sin(2 pi phase), phase in cycles: fw::sin_turns (within 2 ulp, no libm).
float phase_sin(float phase) noexcept { return sin_turns(phase); }

#if QUADFX_FW_MVE
/// out[i] = phase_sin(phase[i]) for the four feet.
void phase_sins(const LegVec& phase, float* out) noexcept {
  // Helium: sin_turns in the four lanes (lanes::sin_turns, the same bits: target test). A
  // phase outside |t| < 2^20 (or NaN) in any lane takes the scalar path.
  static_assert(kNumLegs == 4, "one lane per foot");
  const float32x4_t t = lanes::load(phase.data());
  if (vcmpgtq_f32(vdupq_n_f32(1048576.0f), vabsq_f32(t)) == 0xFFFF) {
    lanes::store(out, lanes::sin_turns(t));
    return;
  }
  for (unsigned i = 0; i < static_cast<unsigned>(kNumLegs); ++i) out[i] = phase_sin(phase[i]);
}
#endif

void put_common_joint_blocks(const RobotDescription& robot, const Sensors& s,
                             const JointVec& last_action, float* q_out, float* qd_out,
                             float* a_out) noexcept {
#if QUADFX_FW_MVE
  // Helium: four joints per instruction (the same subtraction; the outputs need 4-byte
  // alignment only, and no aliasing check is needed: they never overlap the inputs).
  static_assert(kNumJoints % 4 == 0, "joints in groups of four lanes");
  for (unsigned j = 0; j < static_cast<unsigned>(kNumJoints); j += 4) {
    lanes::store(q_out + j, vsubq_f32(lanes::load(&s.q_rad[j]), lanes::load(&robot.default_q_rad[j])));
    lanes::store(qd_out + j, lanes::load(&s.qd_rad_s[j]));
    lanes::store(a_out + j, lanes::load(&last_action[j]));
  }
#else
  for (unsigned j = 0; j < static_cast<unsigned>(kNumJoints); ++j) {
    q_out[j] = s.q_rad[j] - robot.default_q_rad[j];
    qd_out[j] = s.qd_rad_s[j];
    a_out[j] = last_action[j];
  }
#endif
}

}  // namespace

void build_policy_observation(const RobotDescription& robot, const Sensors& s, const Commands& c,
                              const ObservationContext& ctx, float obs[kPolicyObsSize]) noexcept {
  using L = PolicyObsLayout;
  for (unsigned i = 0; i < 3; ++i) {
    obs[L::kGravity + i] = s.projected_gravity[i];
    obs[L::kOmega + i] = s.omega_body_rad_s[i];
  }
  obs[L::kCommandVel + 0] = c.vx_mps;
  obs[L::kCommandVel + 1] = c.vy_mps;
  obs[L::kCommandVel + 2] = c.wz_rad_s;
  obs[L::kFreq] = c.freq_hz;
  obs[L::kDuty] = c.duty;
  obs[L::kComHeightOffset] = c.com_height_offset_m;
  obs[L::kSwingHeight] = c.swing_height_m;
  obs[L::kPitch] = c.pitch_rad;
  put_common_joint_blocks(robot, s, *ctx.last_action, obs + L::kJointPos, obs + L::kJointVel,
                          obs + L::kLastAction);
#if QUADFX_FW_MVE
  phase_sins(*ctx.foot_phase, obs + L::kPhaseSin);
  for (unsigned i = 0; i < static_cast<unsigned>(kNumLegs); ++i) obs[L::kDesiredContact + i] = (*ctx.desired_contact)[i];
#else
  for (unsigned i = 0; i < static_cast<unsigned>(kNumLegs); ++i) {
    obs[L::kPhaseSin + i] = phase_sin((*ctx.foot_phase)[i]);
    obs[L::kDesiredContact + i] = (*ctx.desired_contact)[i];
  }
#endif
}

void build_estimator_input(const RobotDescription& robot, const Sensors& s, const Commands& c,
                           const ObservationContext& ctx,
                           float in[kEstimatorInputSize]) noexcept {
  using L = EstimatorInputLayout;
  for (unsigned i = 0; i < 3; ++i) {
    in[L::kGravity + i] = s.projected_gravity[i];
    in[L::kOmega + i] = s.omega_body_rad_s[i];
  }
  put_common_joint_blocks(robot, s, *ctx.last_action, in + L::kJointPos, in + L::kJointVel,
                          in + L::kLastAction);
  in[L::kCommandVel + 0] = c.vx_mps;
  in[L::kCommandVel + 1] = c.vy_mps;
  in[L::kCommandVel + 2] = c.wz_rad_s;
#if QUADFX_FW_MVE
  phase_sins(*ctx.foot_phase, in + L::kPhaseSin);
#else
  for (unsigned i = 0; i < static_cast<unsigned>(kNumLegs); ++i) {
    in[L::kPhaseSin + i] = phase_sin((*ctx.foot_phase)[i]);
  }
#endif
  if (ctx.state != nullptr) {
    const Vec3& v = ctx.state->estimate().v_yaw_mps;
    in[L::kOdometry + 0] = v.x();
    in[L::kOdometry + 1] = v.y();
    in[L::kFootSpread] = ctx.state->window_spread();
  } else {
    in[L::kOdometry + 0] = in[L::kOdometry + 1] = in[L::kFootSpread] = 0.0f;
  }
#if QUADFX_FW_MVE
  if (ctx.q_des != nullptr) {
    for (unsigned j = 0; j < static_cast<unsigned>(kNumJoints); j += 4)
      lanes::store(in + L::kJointError + j, vsubq_f32(lanes::load(&(*ctx.q_des)[j]), lanes::load(&s.q_rad[j])));
    return;
  }
#endif
  for (unsigned j = 0; j < static_cast<unsigned>(kNumJoints); ++j) {
    in[L::kJointError + j] = ctx.q_des != nullptr ? (*ctx.q_des)[j] - s.q_rad[j] : 0.0f;
  }
}

namespace {

// clang-format off
#define QFX_JOINTS(p) \
  p "FL_hip", p "FL_thigh", p "FL_calf", p "FR_hip", p "FR_thigh", p "FR_calf", \
  p "RL_hip", p "RL_thigh", p "RL_calf", p "RR_hip", p "RR_thigh", p "RR_calf"
constexpr const char* kPolicyNames[kPolicyObsSize] = {
    "gravity_x", "gravity_y", "gravity_z", "omega_x", "omega_y", "omega_z",
    "cmd_vx", "cmd_vy", "cmd_wz", "cmd_freq", "cmd_duty", "cmd_com_height_offset",
    "cmd_swing_height", "cmd_pitch",
    QFX_JOINTS("q_"), QFX_JOINTS("qd_"), QFX_JOINTS("last_action_"),
    "phase_sin_FL", "phase_sin_FR", "phase_sin_RL", "phase_sin_RR",
    "contact_FL", "contact_FR", "contact_RL", "contact_RR",
};
constexpr const char* kEstimatorNames[kEstimatorInputSize] = {
    "gravity_x", "gravity_y", "gravity_z", "omega_x", "omega_y", "omega_z",
    QFX_JOINTS("q_"), QFX_JOINTS("qd_"), QFX_JOINTS("last_action_"),
    "cmd_vx", "cmd_vy", "cmd_wz",
    "phase_sin_FL", "phase_sin_FR", "phase_sin_RL", "phase_sin_RR",
    "odometry_vx", "odometry_vy", "foot_spread",
    QFX_JOINTS("q_err_"),
};
#undef QFX_JOINTS
// clang-format on

}  // namespace

const char* policy_obs_name(int i) noexcept {
  return (i >= 0 && i < kPolicyObsSize) ? kPolicyNames[i] : "";
}

const char* estimator_input_name(int i) noexcept {
  return (i >= 0 && i < kEstimatorInputSize) ? kEstimatorNames[i] : "";
}

}  // namespace quadfx::fw
