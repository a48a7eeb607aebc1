// The supervisor's actuation limits as invariants, and the failsafe ladder of the control loop.
//
// Property: for any measured state and any controller output, what clamp_actuation returns
// satisfies check_actuation (PD torque bound over the next period, quadfx/fw/pd.hpp, within the
// joint's torque limit; targets and gains in range), and so does every output of the loop.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "limit_cases.hpp"
#include "quadfx/app/control_loop.hpp"
#include "quadfx/app/safety.hpp"
#include "quadfx/fw/pd.hpp"
#include "quadfx/fw/robot.hpp"

namespace ql = quadfx::link;
namespace fw = quadfx::fw;
namespace app = quadfx::app;
namespace qt = quadfx::testing;
using ql::SafetyMode;
using ql::StatusCounter;

namespace {

fw::Sensors standing() {
  fw::Sensors s;
  s.q_rad = fw::kGo1.default_q_rad;
  return s;
}

/// The worst |torque| the PD law produces over the period, by stepping the joint at constant
/// acceleration towards the PD's own target speed: an independent look at pd_torque_bound.
float simulated_peak(const fw::Actuation& a, unsigned j, float q, float qd, float T) {
  float peak = 0.0f;
  const int n = 50;
  for (int i = 0; i <= n; ++i) {
    const float t = T * static_cast<float>(i) / n;
    // The speed moves linearly from qd to qd_des (the damping's pull), the angle integrates it.
    const float qd_t = qd + (a.qd_des_rad_s[j] - qd) * (t / T);
    const float q_t = q + 0.5f * (qd + qd_t) * t;
    peak = std::max(peak, std::fabs(fw::pd_torque(a, j, q_t, qd_t)));
  }
  return peak;
}

}  // namespace

TEST(PdLaw, BoundCoversTheTorqueOverThePeriod) {
  qt::XorShift r;
  for (int k = 0; k < 20000; ++k) {
    fw::Sensors s;
    fw::Actuation a;
    qt::make_case(r, fw::kGo1, true, s, a);
    for (unsigned j = 0; j < 12; ++j) {
      if (!(std::fabs(a.q_des_rad[j]) < 10.0f && std::fabs(a.qd_des_rad_s[j]) < 100.0f && a.kp_nm_rad[j] >= 0.0f &&
            a.kp_nm_rad[j] < 200.0f && a.kd_nm_s_rad[j] >= 0.0f && a.kd_nm_s_rad[j] < 20.0f &&
            std::fabs(a.tau_ff_nm[j]) < 100.0f))
        continue;
      const float bound = fw::pd_torque_bound_over_period(a, j, s.q_rad[j], s.qd_rad_s[j], 0.005f);
      ASSERT_LE(simulated_peak(a, j, s.q_rad[j], s.qd_rad_s[j], 0.005f), bound * 1.0001f + 1e-4f) << k;
      ASSERT_GE(bound, std::fabs(fw::pd_torque(a, j, s.q_rad[j], s.qd_rad_s[j])) * 0.9999f);
    }
  }
}

TEST(PdLaw, MotorTorqueFollowsTheEnvelope) {
  const fw::JointLimits& lim = fw::kGo1.limits[0];
  EXPECT_EQ(fw::motor_torque(100.0f, 0.0f, lim), lim.tau_max_nm);
  EXPECT_EQ(fw::motor_torque(-100.0f, 0.0f, lim), -lim.tau_max_nm);
  EXPECT_FLOAT_EQ(fw::motor_torque(100.0f, 0.5f * lim.qd_max_rad_s, lim), 0.5f * lim.tau_max_nm);
  EXPECT_EQ(fw::motor_torque(100.0f, -0.5f * lim.qd_max_rad_s, lim), lim.tau_max_nm);  // braking: full
  EXPECT_EQ(fw::motor_torque(5.0f, 2.0f * lim.qd_max_rad_s, lim), 0.0f);
}

// The two outputs the limits once let through (-301 Nm and 132 Nm, counted as clamped).
TEST(SupervisorLimits, LargeKdWithAFarVelocityTargetIsLimited) {
  const app::Supervisor sup(fw::kGo1);
  const fw::Sensors s = standing();
  fw::Actuation a;
  sup.damping_actuation(s.q_rad, a);
  for (unsigned j = 0; j < 12; ++j) {
    a.kp_nm_rad[j] = 0.0f;
    a.kd_nm_s_rad[j] = 10.0f;
    a.qd_des_rad_s[j] = -30.0f;
  }
  const app::ClampCounts n = sup.clamp_actuation(s, a);
  EXPECT_EQ(n.clamped, 12u);
  EXPECT_FALSE(sup.check_actuation(s, a));
  for (unsigned j = 0; j < 12; ++j) {
    const float tau = fw::pd_torque(a, j, s.q_rad[j], s.qd_rad_s[j]);
    EXPECT_LE(std::fabs(tau), fw::kGo1.limits[j % 3].tau_max_nm);
    EXPECT_LT(tau, -0.99f * fw::kGo1.limits[j % 3].tau_max_nm);  // as much as allowed, the same sign
    EXPECT_EQ(a.kd_nm_s_rad[j], 10.0f);                             // the damping gain is kept
  }
}

TEST(SupervisorLimits, TargetPinnedAtTheJointLimitIsLimited) {
  const app::Supervisor sup(fw::kGo1);
  fw::Sensors s = standing();
  fw::Actuation a;
  for (unsigned j = 0; j < 12; ++j) {
    const fw::JointLimits& lim = fw::kGo1.limits[j % 3];
    s.q_rad[j] = lim.q_min_rad - 0.34f;  // beyond the range, still a plausible reading
    s.qd_rad_s[j] = -2.9f * lim.qd_max_rad_s;
    a.q_des_rad[j] = lim.q_min_rad;
    a.kp_nm_rad[j] = 100.0f;
    a.kd_nm_s_rad[j] = 10.0f;
    a.qd_des_rad_s[j] = 0.0f;
    a.tau_ff_nm[j] = 0.0f;
  }
  ASSERT_EQ(sup.check_sensors(s), app::SensorCheck::Ok);
  sup.clamp_actuation(s, a);
  EXPECT_FALSE(sup.check_actuation(s, a));
}

TEST(SupervisorLimits, PropertyOverRandomAndAdversarialInputs) {
  const app::Supervisor sup(fw::kGo1);
  qt::XorShift r;
  int limited = 0, faults = 0;
  const int kCases = 200000;
  for (int k = 0; k < kCases; ++k) {
    fw::Sensors s;
    fw::Actuation a;
    qt::make_case(r, fw::kGo1, k % 8 != 0, s, a);
    const bool was_ok = !sup.check_actuation(s, a);
    const app::ClampCounts n = sup.clamp_actuation(s, a);
    const app::LimitViolation v = sup.check_actuation(s, a);
    ASSERT_FALSE(v) << "case " << k << " joint " << v.joint << " excess " << v.torque_excess << " Nm";
    if (was_ok) {
      ASSERT_EQ(n.clamped + n.replaced, 0u) << "case " << k << ": a valid actuation was changed";
    }
    limited += n.clamped > 0;
    faults += n.replaced > 0;
  }
  // The cases reach every path: most need limiting, some carry a non-finite value.
  EXPECT_GT(limited, kCases / 2);
  EXPECT_GT(faults, kCases / 10);
}

TEST(SupervisorLimits, ValidActuationPassesUnchanged) {
  const app::Supervisor sup(fw::kGo1);
  const fw::Sensors s = standing();
  fw::Actuation a;
  for (unsigned j = 0; j < 12; ++j) {
    a.q_des_rad[j] = s.q_rad[j] + 0.1f;
    a.kp_nm_rad[j] = 40.0f;
    a.kd_nm_s_rad[j] = 1.5f;
    a.tau_ff_nm[j] = 2.0f;
  }
  fw::Actuation b = a;
  const app::ClampCounts n = sup.clamp_actuation(s, b);
  EXPECT_EQ(n.clamped, 0u);
  EXPECT_EQ(b.q_des_rad, a.q_des_rad);
  EXPECT_EQ(b.kp_nm_rad, a.kp_nm_rad);
}

TEST(SupervisorLimits, CheckActuationReportsEachKindOfViolation) {
  const app::Supervisor sup(fw::kGo1);
  const fw::Sensors s = standing();
  fw::Actuation ok;
  sup.damping_actuation(s.q_rad, ok);
  ASSERT_FALSE(sup.check_actuation(s, ok));
  fw::Actuation a = ok;
  a.kp_nm_rad[4] = 100.0f;
  a.q_des_rad[4] = s.q_rad[4] + 0.5f;  // 50 Nm
  app::LimitViolation v = sup.check_actuation(s, a);
  EXPECT_EQ(v.joint, 4);
  EXPECT_NEAR(v.torque_excess, 50.0f - 23.7f, 1e-3f);
  a = ok;
  a.q_des_rad[2] = 0.0f;  // calf range ends at -0.916
  EXPECT_TRUE(sup.check_actuation(s, a).target_out);
  a = ok;
  a.kd_nm_s_rad[7] = -1.0f;
  EXPECT_TRUE(sup.check_actuation(s, a).gain_out);
  a = ok;
  a.tau_ff_nm[11] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(sup.check_actuation(s, a).non_finite);
}

// ---- the failsafe ladder

namespace {

class ScriptedController final : public fw::Controller {
 public:
  void reset() noexcept override {
    ++resets;
    telemetry_ = fw::Telemetry{};
  }
  void step(const fw::Sensors& s, const fw::Commands&, fw::Actuation& out) noexcept override {
    ++steps;
    ++telemetry_.policy_steps;
    telemetry_.desired_contact = contact;
    if (adversarial) {
      fw::Sensors dummy;
      qt::make_case(rng, fw::kGo1, true, dummy, out);
      return;
    }
    for (unsigned j = 0; j < 12; ++j) {
      out.q_des_rad[j] = s.q_rad[j] + 0.2f;
      out.qd_des_rad_s[j] = 1.0f;
      out.kp_nm_rad[j] = 20.0f;
      out.kd_nm_s_rad[j] = 0.5f;
      out.tau_ff_nm[j] = 1.0f;
    }
  }
  const fw::Telemetry& telemetry() const noexcept override { return telemetry_; }
  int resets = 0, steps = 0;
  bool adversarial = false;
  fw::LegVec contact{1.0f, 0.0f, 0.0f, 1.0f};  // trot: FL + RR in stance
  qt::XorShift rng;

 private:
  fw::Telemetry telemetry_{};
};

struct Ladder : ::testing::Test {
  ScriptedController ctrl;
  app::ControlLoop loop{ctrl, fw::kGo1, nullptr, nullptr};
  fw::Sensors s = standing();
  std::uint32_t tick = 0;
  std::uint16_t seq = 0;

  void period(const fw::Sensors* sensors) {
    std::uint8_t buf[ql::kMaxWireSize];
    if (sensors) {
      ql::SensorFrame f;
      f.tick = ++tick;
      f.sensors = *sensors;
      loop.receive(buf, ql::encode(f, seq++, buf, sizeof buf));
    } else {
      ++tick;
    }
    loop.receive(buf, ql::encode(ql::SyncFrame{tick}, seq++, buf, sizeof buf));
    ASSERT_FALSE(loop.supervisor().check_actuation(loop.limited_state(), loop.last_output().actuation))
        << "tick " << tick;
  }
  void run(int n, const fw::Sensors* sensors) {
    for (int i = 0; i < n; ++i) period(sensors);
  }
};

}  // namespace

TEST_F(Ladder, ShortOutageHoldsAStanceForTheGaitPhase) {
  const app::SafetyConfig& cfg = loop.supervisor().config();
  run(10, &s);
  const fw::Actuation last = loop.last_output().actuation;
  period(nullptr);
  EXPECT_EQ(loop.mode(), SafetyMode::Hold);
  period(nullptr);
  EXPECT_EQ(loop.mode(), SafetyMode::Stance);
  const int steps = ctrl.steps;
  const int blend = static_cast<int>(cfg.stance_blend_s / cfg.period_s) + 2;
  run(blend, nullptr);
  EXPECT_EQ(ctrl.steps, steps);  // the controller is paused
  const fw::Actuation& a = loop.last_output().actuation;
  for (unsigned j = 0; j < 12; ++j) {
    const unsigned leg = j / 3;
    const bool support = leg == 0 || leg == 3;
    // Stance legs hold the target of the hold step; swing legs stand in the default pose.
    EXPECT_NEAR(a.q_des_rad[j], support ? last.q_des_rad[j] + 0.0f : fw::kGo1.default_q_rad[j], support ? 0.25f : 1e-6f)
        << j;
    EXPECT_FLOAT_EQ(a.kp_nm_rad[j], cfg.stance_kp_nm_rad);
    EXPECT_FLOAT_EQ(a.kd_nm_s_rad[j], cfg.stance_kd_nm_s_rad);
    EXPECT_EQ(a.tau_ff_nm[j], 0.0f);
    EXPECT_EQ(a.qd_des_rad_s[j], 0.0f);
  }
  EXPECT_EQ(loop.counter(StatusCounter::DampingEntries), 0u);
  period(&s);
  EXPECT_EQ(loop.mode(), SafetyMode::Run);
  EXPECT_EQ(loop.counter(StatusCounter::StanceEntries), 1u);
  EXPECT_EQ(loop.counter(StatusCounter::StanceRecoveries), 1u);
  EXPECT_EQ(loop.counter(StatusCounter::StancePeriods), static_cast<std::uint32_t>(blend + 1));
  EXPECT_EQ(loop.counter(StatusCounter::HoldPeriods), 1u);
}

TEST_F(Ladder, GainsRampFromTheLastCommand) {
  run(5, &s);
  run(2, nullptr);  // hold, then the first stance period
  const app::SafetyConfig& cfg = loop.supervisor().config();
  const float g = cfg.period_s / cfg.stance_ramp_s;
  const fw::Actuation& a = loop.last_output().actuation;
  EXPECT_NEAR(a.kp_nm_rad[0], 20.0f + g * (cfg.stance_kp_nm_rad - 20.0f), 1e-4f);
  EXPECT_NEAR(a.tau_ff_nm[0], (1.0f - g) * 1.0f, 1e-5f);
}

TEST_F(Ladder, OutageBeyondTheStanceEndsInDamping) {
  const app::SafetyConfig& cfg = loop.supervisor().config();
  run(5, &s);
  run(cfg.stance_max_periods, nullptr);
  EXPECT_EQ(loop.mode(), SafetyMode::Stance);
  period(nullptr);
  EXPECT_EQ(loop.mode(), SafetyMode::Damping);
  EXPECT_EQ(loop.counter(StatusCounter::DampingEntries), 1u);
  EXPECT_EQ(loop.counter(StatusCounter::FallDampingEntries), 0u);
  const fw::Actuation& a = loop.last_output().actuation;
  for (unsigned j = 0; j < 12; ++j) EXPECT_EQ(a.kp_nm_rad[j], 0.0f);
  const int resets = ctrl.resets;
  period(&s);
  EXPECT_EQ(loop.mode(), SafetyMode::Run);
  EXPECT_EQ(ctrl.resets, resets + 1);  // a long outage restarts the controller
  EXPECT_EQ(loop.counter(StatusCounter::Recoveries), 1u);
  EXPECT_EQ(loop.counter(StatusCounter::DampingPeriods), 1u);
}

TEST_F(Ladder, FallingBodyGoesStraightToDamping) {
  fw::Sensors tilted = s;
  tilted.projected_gravity = {std::sin(1.0f), 0.0f, -std::cos(1.0f)};  // 57 degrees of roll
  run(5, &tilted);
  run(2, nullptr);
  EXPECT_EQ(loop.mode(), SafetyMode::Damping);
  EXPECT_EQ(loop.counter(StatusCounter::FallDampingEntries), 1u);
  EXPECT_EQ(loop.counter(StatusCounter::StanceEntries), 0u);
  fw::Sensors spinning = s;
  spinning.omega_body_rad_s = {0.0f, -20.0f, 0.0f};
  run(3, &spinning);
  run(2, nullptr);
  EXPECT_EQ(loop.counter(StatusCounter::FallDampingEntries), 2u);
}

TEST_F(Ladder, RecoveryBlendsFromTheFailsafeOutput) {
  const app::SafetyConfig& cfg = loop.supervisor().config();
  run(5, &s);
  run(cfg.stance_max_periods + 1, nullptr);  // damping: kp 0
  ASSERT_EQ(loop.mode(), SafetyMode::Damping);
  std::vector<float> kp;
  for (int i = 0; i < cfg.recovery_blend_periods + 2; ++i) {
    period(&s);
    kp.push_back(loop.last_output().actuation.kp_nm_rad[0]);
  }
  for (std::size_t i = 1; i < kp.size(); ++i) EXPECT_GT(kp[i], kp[i - 1] - 1e-6f) << i;
  EXPECT_NEAR(kp.front(), 20.0f / static_cast<float>(cfg.recovery_blend_periods + 1), 1e-4f);
  EXPECT_EQ(kp.back(), 20.0f);
}

TEST_F(Ladder, RefusedRunStaysInBootAndCounts) {
  loop.refuse_run(3);
  run(10, &s);
  EXPECT_EQ(loop.mode(), SafetyMode::Boot);
  EXPECT_EQ(ctrl.steps, 0);
  EXPECT_EQ(loop.counter(StatusCounter::SelfTestFailures), 3u);
  loop.reset();
  EXPECT_EQ(loop.counter(StatusCounter::SelfTestFailures), 3u);
  run(2, &s);
  EXPECT_EQ(loop.mode(), SafetyMode::Boot);
}

TEST_F(Ladder, EveryOutputWithinLimitsWhateverTheControllerAndSensorsSay) {
  ctrl.adversarial = true;
  qt::XorShift r(/*state=*/{977u});
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int k = 0; k < 20000; ++k) {
    fw::Sensors m = s;
    for (unsigned j = 0; j < 12; ++j) {
      const fw::JointLimits& lim = fw::kGo1.limits[j % 3];
      m.q_rad[j] = r.uniform(lim.q_min_rad - 0.3f, lim.q_max_rad + 0.3f);
      m.qd_rad_s[j] = r.uniform(-2.9f, 2.9f) * lim.qd_max_rad_s;
    }
    const std::uint32_t what = r.next() % 16;
    if (what == 0) m.qd_rad_s[r.next() % 12] = nan;  // rejected: hold / stance / damping
    if (what == 1) {
      period(nullptr);
      continue;
    }
    if (what >= 2 && what <= 3) {
      for (int i = 0; i < 30; ++i) period(nullptr);  // an outage through the ladder
      continue;
    }
    period(&m);
  }
  EXPECT_GT(loop.counter(StatusCounter::TorqueClamps), 10000u);
  EXPECT_GT(loop.counter(StatusCounter::StanceEntries), 100u);
  EXPECT_GT(loop.counter(StatusCounter::ControllerFaults), 1000u);
}

TEST(LadderLink, StanceModeCrossesTheLink) {
  ql::ActuationFrame f;
  f.mode = SafetyMode::Stance;
  std::uint8_t w[ql::kMaxWireSize];
  const std::size_t n = ql::encode(f, 1, w, sizeof w);
  ql::FrameDecoder d;
  int frames = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (d.push(w[i]) != ql::FrameDecoder::Result::Frame) continue;
    ql::ActuationFrame g;
    ASSERT_TRUE(ql::decode_body(d.frame().body, d.frame().body_size, g));
    EXPECT_EQ(g.mode, SafetyMode::Stance);
    ++frames;
  }
  EXPECT_EQ(frames, 1);
  EXPECT_STREQ(ql::safety_mode_name(SafetyMode::Stance), "stance");
}

TEST_F(Ladder, ShortStanceBlendsBackOverItsOwnLength) {
  run(5, &s);
  run(3, nullptr);  // hold + two stance periods
  ASSERT_EQ(loop.mode(), SafetyMode::Stance);
  run(3, &s);  // the outage lasted 3 periods: 3 blended periods (controller share 1/4 .. 3/4)
  EXPECT_NE(loop.last_output().actuation.kp_nm_rad[0], 20.0f);
  period(&s);  // then the controller's output alone
  EXPECT_EQ(loop.last_output().actuation.kp_nm_rad[0], 20.0f);
  EXPECT_EQ(loop.last_output().actuation.tau_ff_nm[0], 1.0f);
}

TEST_F(Ladder, StanceIsLimitedOnTheJointsAtRestNotOnTheirLastVelocity) {
  // The last valid frame caught the legs mid-swing, the knees at 25 rad/s. The stance brings
  // the joints to rest (qd_des -> 0, kd 3): limited on that stale speed, the clamp would move
  // every knee's qd_des back towards 25 rad/s and hold it there for the whole outage.
  const app::SafetyConfig& cfg = loop.supervisor().config();
  fw::Sensors swinging = s;
  for (unsigned leg = 0; leg < 4; ++leg) swinging.qd_rad_s[3 * leg + 2] = 25.0f;
  run(5, &swinging);
  EXPECT_EQ(loop.limited_state().qd_rad_s[2], 25.0f);  // Run: the frame as measured
  run(2 + static_cast<int>(cfg.stance_ramp_s / cfg.period_s) + 2, nullptr);
  ASSERT_EQ(loop.mode(), SafetyMode::Stance);
  const fw::Actuation& a = loop.last_output().actuation;
  for (unsigned j = 0; j < 12; ++j) {
    EXPECT_EQ(loop.limited_state().q_rad[j], swinging.q_rad[j]) << j;
    EXPECT_EQ(loop.limited_state().qd_rad_s[j], 0.0f) << j;
    EXPECT_EQ(a.qd_des_rad_s[j], 0.0f) << j;
    EXPECT_FLOAT_EQ(a.kd_nm_s_rad[j], cfg.stance_kd_nm_s_rad) << j;
  }
  run(cfg.stance_max_periods, nullptr);  // damping, limited on the same state
  ASSERT_EQ(loop.mode(), SafetyMode::Damping);
  EXPECT_EQ(loop.limited_state().qd_rad_s[2], 0.0f);
  period(&swinging);
  EXPECT_EQ(loop.mode(), SafetyMode::Run);
  EXPECT_EQ(loop.limited_state().qd_rad_s[2], 25.0f);
}
