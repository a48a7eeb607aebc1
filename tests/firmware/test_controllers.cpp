// PolicyController / AdaptiveController plumbing with fake network types that have the
// generated models' interface (quadfx/weights/<name>.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "quadfx/fw/adaptive_controller.hpp"
#include "quadfx/fw/policy_controller.hpp"

namespace quadfx::fw {
namespace {

// MLP-like: action = obs[kCommandVel] (vx) on every joint; counts calls.
struct FakePolicy {
  static constexpr int kInputSize = kPolicyObsSize;
  static constexpr int kOutputSize = kActionSize;
  static inline int calls = 0;
  static inline float last_com_offset = 0.0f;
  static void forward_float(const float* raw, float* out) noexcept {
    ++calls;
    last_com_offset = raw[PolicyObsLayout::kComHeightOffset];
    for (int i = 0; i < kOutputSize; ++i) out[i] = raw[PolicyObsLayout::kCommandVel];
  }
};

// Same, plus a float reference that answers the negative.
struct FakePolicyWithReference : FakePolicy {
  static void forward_reference(const float* raw, float* out) noexcept {
    for (int i = 0; i < kOutputSize; ++i) out[i] = -raw[PolicyObsLayout::kCommandVel];
  }
};

// LSTM-like: the state counts steps; output mu = 0.1 * steps, so a reset shows and a state
// that did not persist would show too.
struct FakeEstimator {
  static constexpr int kInputSize = kEstimatorInputSize;
  static constexpr int kOutputSize = 1;
  struct State {
    int steps = 0;
    void reset() noexcept { steps = 0; }
  };
  static void forward_float(const float* /*raw*/, State& s, float* out) noexcept {
    ++s.steps;
    out[0] = 0.1f * static_cast<float>(s.steps);
  }
};

// Outputs whatever the test puts in `value` (a floor switch, a spike, a NaN).
struct ScriptedEstimator {
  static constexpr int kInputSize = kEstimatorInputSize;
  static constexpr int kOutputSize = 1;
  struct State {
    void reset() noexcept {}
  };
  static inline float value = 0.0f;
  static void forward_float(const float* /*raw*/, State& /*s*/, float* out) noexcept { out[0] = value; }
};

// Lower CoM on slippery floors: -0.1 m below mu 0.5, 0 above; speed ignored.
struct FakeTable {
  static float lookup(float mu, float /*speed*/) noexcept { return mu < 0.5f ? -0.1f : 0.0f; }
};

class HostFloatNet final : public FloatNetwork {
 public:
  explicit HostFloatNet(int outputs) : outputs_(outputs) {}
  void reset_state() noexcept override { resets++; }
  void forward(const float* /*raw*/, float* out) noexcept override {
    for (int i = 0; i < outputs_; ++i) out[i] = 0.5f;
    calls++;
  }
  int calls = 0, resets = 0;

 private:
  int outputs_;
};

Sensors standing() {
  Sensors s;
  s.q_rad = kGo1.default_q_rad;
  return s;
}

// The fake policies echo the commanded velocity: these tests take it unshaped (the shaping has
// its own test, PolicyCore.VelocityCommandIsRateLimitedForEverythingDownstream).
// The caller's commands as they are: no velocity ramp, no heading hold (a base that does not
// turn under a yaw command would otherwise see the command grow with the heading error).
PolicyConfig unshaped() {
  PolicyConfig cfg;
  cfg.command_accel_mps2 = 0.0f;
  cfg.heading_gain = 0.0f;
  cfg.position_gain = 0.0f;
  return cfg;
}

TEST(PolicyController, RunsThePolicyAt50HzAndHoldsTheActuation) {
  FakePolicy::calls = 0;
  PolicyConfig held = unshaped();
  held.reference_at_control_rate = false;
  PolicyController<FakePolicy> ctl(kGo1, held);
  Commands c;
  c.vx_mps = 0.4f;
  c.com_height_offset_m = -0.03f;
  Actuation out[8];
  for (auto& a : out) ctl.step(standing(), c, a);
  EXPECT_EQ(FakePolicy::calls, 2);  // steps 0 and 4
  EXPECT_EQ(out[0].q_des_rad, out[3].q_des_rad);
  EXPECT_EQ(ctl.telemetry().policy_steps, 2u);
  EXPECT_FLOAT_EQ(FakePolicy::last_com_offset, -0.03f);
  // Residual: q_des = q_ref + 0.25 * 0.4.
  const JointVec& q_ref = ctl.core().q_ref();
  for (int j = 0; j < kNumJoints; ++j) EXPECT_NEAR(out[4].q_des_rad[j], q_ref[j] + 0.1f, 1e-5f);
  EXPECT_EQ(ctl.mode(), InferenceMode::FixedPoint);
  // Without a float reference the float mode falls back to fixed point and says so.
  EXPECT_FALSE(ctl.float_reference_available());
  EXPECT_EQ(ctl.reset(InferenceMode::FloatReference), InferenceMode::FixedPoint);
}

// DecimatingController: runs_network_next() answers, before each step, whether that step
// calls the network; both controllers take their decimation from it, and a reset restarts it.
TEST(DecimatingController, RunsNetworkNextNamesTheStepThatCallsTheNetwork) {
  FakePolicy::calls = 0;
  PolicyController<FakePolicy> policy(kGo1, unshaped());
  AdaptiveController<FakePolicy, FakeEstimator, FakeTable> adaptive(kGo1, unshaped());
  Commands c;
  c.vx_mps = 0.4f;
  Actuation out;
  for (int k = 0; k < 11; ++k) {
    for (Controller* ctl : {static_cast<Controller*>(&policy), static_cast<Controller*>(&adaptive)}) {
      const bool next = ctl == &policy ? policy.runs_network_next() : adaptive.runs_network_next();
      EXPECT_EQ(next, k % Rates::kDecimation == 0) << "step " << k;
      const int before = FakePolicy::calls;
      ctl->step(standing(), c, out);
      EXPECT_EQ(FakePolicy::calls - before, next ? 1 : 0) << "step " << k;
    }
    EXPECT_EQ(policy.control_steps(), static_cast<std::uint32_t>(k + 1));
  }
  // Step 11 is not a network step; after a reset the next one is.
  EXPECT_FALSE(policy.runs_network_next());
  policy.reset();
  adaptive.reset();
  EXPECT_TRUE(policy.runs_network_next());
  EXPECT_TRUE(adaptive.runs_network_next());
  EXPECT_EQ(policy.control_steps(), 0u);
}

TEST(PolicyController, ReferenceAtControlRateMovesTargetsUnderTheHeldResidual) {
  FakePolicy::calls = 0;
  PolicyController<FakePolicy> ctl(kGo1, unshaped());  // default: reference at the control rate
  ASSERT_TRUE(ctl.core().config().reference_at_control_rate);
  Commands c;
  c.vx_mps = 0.4f;
  Actuation out[8];
  for (int k = 0; k < 8; ++k) {
    ctl.step(standing(), c, out[k]);
    // Residual 0.25 * 0.4 held on top of the reference of this very control step.
    const JointVec& q_ref = ctl.core().q_ref();
    for (int j = 0; j < kNumJoints; ++j) EXPECT_NEAR(out[k].q_des_rad[j], q_ref[j] + 0.1f, 1e-5f);
  }
  EXPECT_EQ(FakePolicy::calls, 2);  // the network still runs at 50 Hz
  EXPECT_NE(out[0].q_des_rad, out[3].q_des_rad);  // but the reference moved in between
}

TEST(PolicyController, FloatReferenceModeSelectableAtReset) {
  PolicyController<FakePolicyWithReference> ctl(kGo1, unshaped());
  ASSERT_TRUE(ctl.float_reference_available());
  Commands c;
  c.vx_mps = 0.4f;
  Actuation out;
  EXPECT_EQ(ctl.reset(InferenceMode::FloatReference), InferenceMode::FloatReference);
  ctl.step(standing(), c, out);
  EXPECT_FLOAT_EQ(ctl.action()[0], -0.4f);
  ctl.reset(InferenceMode::FixedPoint);
  ctl.step(standing(), c, out);
  EXPECT_FLOAT_EQ(ctl.action()[0], 0.4f);
  // A host float network takes precedence.
  HostFloatNet net(kActionSize);
  ctl.set_float_reference(&net);
  ctl.reset(InferenceMode::FloatReference);
  EXPECT_EQ(net.resets, 1);
  ctl.step(standing(), c, out);
  EXPECT_EQ(net.calls, 1);
  EXPECT_FLOAT_EQ(ctl.action()[0], 0.5f);
  // reset() keeps the selected mode.
  ctl.reset();
  EXPECT_EQ(ctl.mode(), InferenceMode::FloatReference);
}

TEST(AdaptiveController, EstimatorStatePersistsAndDrivesTheComHeight) {
  using Ctl = AdaptiveController<FakePolicy, FakeEstimator, FakeTable>;
  AdaptiveConfig acfg;
  acfg.warmup_policy_steps = 2;
  acfg.max_offset_rate_m_s = 0.5f;  // 0.01 m per policy step
  acfg.estimate_filter_tau_s = 0.0f;  // the raw estimate (the low-pass has its own test)
  Ctl ctl(kGo1, PolicyConfig{}, acfg);
  Commands c;
  c.vx_mps = 1.0f;
  c.com_height_offset_m = 0.05f;  // ignored: the decision layer decides
  Actuation out;
  float prev_h = 0.0f;
  for (int k = 0; k < 4 * 12; ++k) {
    ctl.step(standing(), c, out);
    if (k % 4 != 0) continue;
    const int n = k / 4 + 1;  // estimator steps so far
    // State persisted: the estimate grows by 0.1 per policy step.
    EXPECT_NEAR(ctl.friction_estimate(), 0.1f * static_cast<float>(n), 1e-5f);
    EXPECT_NEAR(ctl.telemetry().friction_estimate, ctl.friction_estimate(), 1e-6f);
    const float h = ctl.com_height_offset_m();
    if (n <= 2) {
      EXPECT_EQ(h, 0.0f);  // warm-up
    } else if (ctl.friction_estimate() < 0.5f) {
      EXPECT_NEAR(h, prev_h - 0.01f, 1e-6f);  // rate-limited descent towards -0.1
    } else {
      EXPECT_GE(h, prev_h - 1e-6f);  // back up towards 0
    }
    EXPECT_FLOAT_EQ(ctl.telemetry().com_height_offset_m, h);
    EXPECT_FLOAT_EQ(FakePolicy::last_com_offset, h);
    EXPECT_FLOAT_EQ(ctl.observation()[PolicyObsLayout::kComHeightOffset], h);
    prev_h = h;
  }
  // Reset clears the LSTM state.
  ctl.reset();
  ctl.step(standing(), c, out);
  EXPECT_NEAR(ctl.friction_estimate(), 0.1f, 1e-6f);
  EXPECT_EQ(ctl.com_height_offset_m(), 0.0f);
}

TEST(AdaptiveController, EstimateIsLowPassedBeforeTheTable) {
  using Ctl = AdaptiveController<FakePolicy, ScriptedEstimator, FakeTable>;
  AdaptiveConfig acfg;
  acfg.warmup_policy_steps = 0;
  acfg.estimate_filter_tau_s = 0.1f;
  const float a = Rates::kPolicyDt / (0.1f + Rates::kPolicyDt);  // 1/6 per policy step
  Ctl ctl(kGo1, PolicyConfig{}, acfg);
  Commands c;
  c.vx_mps = 1.0f;
  Actuation out;
  auto policy_step = [&] {
    for (int k = 0; k < Rates::kDecimation; ++k) ctl.step(standing(), c, out);
  };
  // The first step after a reset takes the network's output (no lag from 0).
  ScriptedEstimator::value = 1.0f;
  policy_step();
  EXPECT_FLOAT_EQ(ctl.friction_estimate(), 1.0f);
  // A floor switch: the raw output jumps, the estimate follows exp(-t / tau).
  ScriptedEstimator::value = 0.2f;
  float expected = 1.0f;
  for (int n = 1; n <= 10; ++n) {
    policy_step();
    expected += a * (0.2f - expected);
    EXPECT_NEAR(ctl.friction_estimate(), expected, 1e-6f) << "step " << n;
    // The table sees the filtered value: the CoM stays up until it is below the table's 0.5
    // (the raw 0.2 would lower it from the first step).
    if (expected >= 0.5f) {
      EXPECT_EQ(ctl.com_height_offset_m(), 0.0f) << "step " << n;
    }
    EXPECT_FLOAT_EQ(ctl.friction_estimate_raw(), 0.2f);
    EXPECT_FLOAT_EQ(ctl.telemetry().friction_estimate, ctl.friction_estimate());
  }
  EXPECT_LT(ctl.friction_estimate(), 0.2f + 0.8f * 0.17f);  // 10 steps (2 tau): (5/6)^10 = 0.16 of the step left
  EXPECT_LT(ctl.com_height_offset_m(), 0.0f);  // at 0.33 the table lowers it
  // A one-step spike of +0.6 moves the estimate by a sixth of it.
  for (int n = 0; n < 60; ++n) policy_step();
  ASSERT_NEAR(ctl.friction_estimate(), 0.2f, 1e-4f);
  ScriptedEstimator::value = 0.8f;
  policy_step();
  EXPECT_NEAR(ctl.friction_estimate(), 0.2f + a * 0.6f, 1e-4f);
  // A NaN output holds the last finite one, and the estimate goes on towards it.
  ScriptedEstimator::value = std::numeric_limits<float>::quiet_NaN();
  const float before = ctl.friction_estimate();
  policy_step();
  EXPECT_FLOAT_EQ(ctl.friction_estimate_raw(), 0.8f);
  EXPECT_NEAR(ctl.friction_estimate(), before + a * (0.8f - before), 1e-6f);
  // tau 0: the raw estimate.
  acfg.estimate_filter_tau_s = 0.0f;
  Ctl raw(kGo1, PolicyConfig{}, acfg);
  ScriptedEstimator::value = 1.0f;
  for (int k = 0; k < Rates::kDecimation; ++k) raw.step(standing(), c, out);
  ScriptedEstimator::value = 0.2f;
  for (int k = 0; k < Rates::kDecimation; ++k) raw.step(standing(), c, out);
  EXPECT_FLOAT_EQ(raw.friction_estimate(), 0.2f);
  // Reset: the next step takes the raw output again.
  ctl.reset();
  ScriptedEstimator::value = 0.5f;
  policy_step();
  EXPECT_FLOAT_EQ(ctl.friction_estimate(), 0.5f);
}

TEST(AdaptiveController, EstimatorInputCarriesCommandsAndLastAction) {
  using Ctl = AdaptiveController<FakePolicy, FakeEstimator, FakeTable>;
  Ctl ctl(kGo1, unshaped());
  Commands c;
  c.vx_mps = 0.7f;
  c.wz_rad_s = -0.2f;
  Actuation out;
  for (int k = 0; k < 5; ++k) ctl.step(standing(), c, out);
  // Second policy step: last action is the first step's (0.7 on every joint, clipped to 3).
  EXPECT_FLOAT_EQ(ctl.estimator_input()[EstimatorInputLayout::kLastAction + 4], 0.7f);
  EXPECT_FLOAT_EQ(ctl.estimator_input()[EstimatorInputLayout::kCommandVel], 0.7f);
  EXPECT_FLOAT_EQ(ctl.estimator_input()[EstimatorInputLayout::kCommandVel + 2], -0.2f);
}

}  // namespace
}  // namespace quadfx::fw

#include "quadfx/fw/deployed_models.hpp"

namespace quadfx::fw {
namespace {

TEST(DeployedControllers, GeneratedNetworksRunInTheLoop) {
  DeployedAdaptiveController ctl;
  ctl.reset(InferenceMode::FixedPoint);
  Commands c;
  c.vx_mps = 1.0f;
  Sensors s = standing();
  Actuation out;
  float first_mu = 0.0f;
  bool mu_changed = false;
  for (int k = 0; k < 200; ++k) {
    s.qd_rad_s[0] = 0.1f * static_cast<float>(k % 7);  // something for the LSTM to see
    ctl.step(s, c, out);
    for (int j = 0; j < kNumJoints; ++j) {
      ASSERT_TRUE(std::isfinite(out.q_des_rad[j]));
      const auto& lim = kGo1.limits[static_cast<unsigned>(j % 3)];
      ASSERT_GE(out.q_des_rad[j], lim.q_min_rad);
      ASSERT_LE(out.q_des_rad[j], lim.q_max_rad);
    }
    ASSERT_TRUE(std::isfinite(ctl.friction_estimate()));
    if (k == 0) first_mu = ctl.friction_estimate();
    if (std::fabs(ctl.friction_estimate() - first_mu) > 1e-6f) mu_changed = true;
  }
  EXPECT_TRUE(mu_changed) << "the estimator's recurrent state never changed its output";
  EXPECT_EQ(ctl.telemetry().policy_steps, 50u);
  DeployedPolicyController pol;
  pol.reset(InferenceMode::FixedPoint);
  pol.step(standing(), c, out);
  EXPECT_EQ(pol.telemetry().policy_steps, 1u);
}

}  // namespace
}  // namespace quadfx::fw
