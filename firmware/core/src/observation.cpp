#include "quadfx/fw/observation.hpp"

#include <cmath>
#include <initializer_list>

#include "quadfx/fw/fastmath.hpp"

#include "quadfx/fw/joint_lanes.hpp"

namespace quadfx::fw {

namespace {

/// sin(2 pi phase), phase in cycles: fw::sin_turns (within 2 ulp, no libm).
float phase_sin(float phase) noexcept { return sin_turns(phase); }

/// out[i] = phase_sin(phase[i]) for the four feet.
void phase_sins(const LegVec& phase, float* out) noexcept {
#if QUADFX_FW_MVE
  // Helium: sin_turns in the four lanes, operation for operation as the compiler builds the
  // scalar one on this core (its FMA contractions made explicit; both kernels evaluated, the
  // quadrant selects and negates): the same bits (target test). A phase outside |t| < 2^20
  // (or NaN) in any lane takes the scalar path.
  static_assert(kNumLegs == 4, "one lane per foot");
  const float32x4_t t = vld1q_f32(phase.data());
  if (vcmpgtq_f32(vdupq_n_f32(1048576.0f), vabsq_f32(t)) == 0xFFFF) {
    const float32x4_t t4 = vmulq_n_f32(t, 4.0f);  // exact
    const float32x4_t shifted = vaddq_n_f32(t4, detail::kRoundShift);
    const float32x4_t r = vmulq_n_f32(vsubq_f32(t4, vsubq_n_f32(shifted, detail::kRoundShift)), 1.57079632679489661923f);
    const float32x4_t z = vmulq_f32(r, r);
    auto poly = [z](float c_hi, std::initializer_list<float> cs) noexcept {  // c_hi z^n + ... (Horner, fused)
      float32x4_t p = vdupq_n_f32(c_hi);
      for (float c : cs) p = vfmaq_f32(vdupq_n_f32(c), z, p);
      return p;
    };
    // detail::kernel_sin: r + (r z) (S1 + z ps), ps = S2 + z (S3 + ... z S6).
    const float32x4_t ps = poly(1.5896910177e-10f, {-2.5050759689e-08f, 2.7557314297e-06f, -1.9841270114e-04f, 8.3333337680e-03f});
    const float32x4_t sin_r = vfmaq_f32(r, vmulq_f32(r, z), vfmaq_f32(vdupq_n_f32(-1.6666667163e-01f), z, ps));
    // detail::kernel_cos: 1 - (0.5 z - z pc), pc = z (C1 + z (C2 + ... z C6)).
    const float32x4_t pc = vmulq_f32(z, poly(-1.1359647598e-11f, {2.0875723372e-09f, -2.7557314297e-07f, 2.4801587642e-05f,
                                                                  -1.3888889225e-03f, 4.1666667908e-02f}));
    const float32x4_t cos_r = vsubq_f32(vdupq_n_f32(1.0f), vfmaq_n_f32(vnegq_f32(vmulq_f32(z, pc)), z, 0.5f));
    const uint32x4_t quadrant = vreinterpretq_u32_f32(shifted);  // its low two bits (detail::rounded_int)
    const float32x4_t v = vpselq_f32(cos_r, sin_r, vcmpeqq_u32(vandq_u32(quadrant, vdupq_n_u32(1u)), vdupq_n_u32(1u)));
    const uint32x4_t sign = vshlq_n_u32(vandq_u32(quadrant, vdupq_n_u32(2u)), 30);  // quadrants 2, 3: -
    vst1q_f32(out, vreinterpretq_f32_u32(veorq_u32(vreinterpretq_u32_f32(v), sign)));
    return;
  }
#endif
  for (unsigned i = 0; i < static_cast<unsigned>(kNumLegs); ++i) out[i] = phase_sin(phase[i]);
}

void put_common_joint_blocks(const RobotDescription& robot, const Sensors& s,
                             const JointVec& last_action, float* q_out, float* qd_out,
                             float* a_out) noexcept {
#if QUADFX_FW_MVE
  // Helium: four joints per instruction (the same subtraction; the outputs need 4-byte
  // alignment only, and no aliasing check is needed: they never overlap the inputs).
  static_assert(kNumJoints % 4 == 0, "joints in groups of four lanes");
  for (unsigned j = 0; j < static_cast<unsigned>(kNumJoints); j += 4) {
    vst1q_f32(q_out + j, vsubq_f32(vld1q_f32(&s.q_rad[j]), vld1q_f32(&robot.default_q_rad[j])));
    vst1q_f32(qd_out + j, vld1q_f32(&s.qd_rad_s[j]));
    vst1q_f32(a_out + j, vld1q_f32(&last_action[j]));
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
  phase_sins(*ctx.foot_phase, obs + L::kPhaseSin);
  for (unsigned i = 0; i < static_cast<unsigned>(kNumLegs); ++i) obs[L::kDesiredContact + i] = (*ctx.desired_contact)[i];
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
  phase_sins(*ctx.foot_phase, in + L::kPhaseSin);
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
      vst1q_f32(in + L::kJointError + j, vsubq_f32(vld1q_f32(&(*ctx.q_des)[j]), vld1q_f32(&s.q_rad[j])));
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
