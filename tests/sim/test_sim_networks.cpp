// Closed loop: the network controllers (policy, adaptive) through the simulator's registry,
// fixed point and --float: the loop runs, stays finite, honours --com-height, and the float
// reference and the fixed-point path agree on the actions within codegen's report. What the
// trained networks achieve (speed, falls, slip, settling) is asserted in test_sim_claims.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quadfx/fw/adaptive_controller.hpp"
#include "quadfx/sim/controllers.hpp"
#include "quadfx/sim/run.hpp"
#include "quadfx/sim/world.hpp"

namespace quadfx::sim {
namespace {

constexpr int kDecimation = 4;  // fw::Rates::kDecimation: one policy step per 4 control steps

bool finite(const fw::Actuation& a) {
  for (int j = 0; j < fw::kNumJoints; ++j) {
    const auto u = static_cast<std::size_t>(j);
    for (float v : {a.q_des_rad[u], a.qd_des_rad_s[u], a.kp_nm_rad[u], a.kd_nm_s_rad[u], a.tau_ff_nm[u]}) {
      if (!std::isfinite(v)) return false;
    }
  }
  return true;
}

fw::Commands trot_commands() {
  fw::Commands k;
  k.gait = fw::Gait::Trot;
  k.vx_mps = 0.5f;
  k.freq_hz = 2.0f;
  return k;
}

// A recorded episode of the controller trotting (trot_commands), not stopped by a fall.
RunConfig trot_episode(const std::string& controller, double seconds) {
  RunConfig c;
  c.controller = controller;
  c.commands = trot_commands();
  c.seconds = seconds;
  c.stop_on_fall = false;
  return c;
}

// Steps the controller `seconds` in a World; checks every actuation is finite.
void run_finite(const std::string& name, const ControllerOptions& opts, double seconds) {
  World world(WorldConfig{});
  world.reset();
  auto owned = make_controller(name, opts);
  fw::Controller& c = owned->get();
  c.reset();
  fw::Commands k = trot_commands();
  if (opts.com_height_offset_m) k.com_height_offset_m = *opts.com_height_offset_m;
  fw::Actuation act{};
  const int steps = static_cast<int>(seconds / 0.005);
  int bad = 0;
  for (int i = 0; i < steps; ++i) {
    c.step(world.sensors(), k, act);
    if (!finite(act)) ++bad;
    world.apply(act);
    world.step();
    const fw::Telemetry& t = c.telemetry();
    ASSERT_TRUE(std::isfinite(t.com_height_offset_m)) << name << " step " << i;
    ASSERT_TRUE(std::isfinite(t.friction_estimate)) << name << " step " << i;
  }
  EXPECT_EQ(bad, 0) << name << ": non-finite actuation in " << bad << " of " << steps << " steps";
}

TEST(SimNetworks, RegistryListsPolicyAndAdaptive) {
  if (!has_network_controllers()) GTEST_SKIP() << "no generated networks in this build";
  const std::string names = controller_names();
  EXPECT_NE(names.find("policy"), std::string::npos) << names;
  EXPECT_NE(names.find("adaptive"), std::string::npos) << names;
}

TEST(SimNetworks, PolicyAndAdaptiveRunFiniteFixedPoint) {
  if (!has_network_controllers()) GTEST_SKIP() << "no generated networks in this build";
  ControllerOptions opts;
  run_finite("adaptive", opts, 3.0);
  opts.com_height_offset_m = -0.05f;
  run_finite("policy", opts, 3.0);
}

TEST(SimNetworks, PolicyAndAdaptiveRunFiniteFloat) {
  if (!has_network_controllers() || !has_float_inference()) GTEST_SKIP() << "--float not available in this build";
  ControllerOptions opts;
  opts.float_inference = true;
  run_finite("adaptive", opts, 3.0);
  opts.com_height_offset_m = -0.05f;
  run_finite("policy", opts, 3.0);
}

TEST(SimNetworks, RunEpisodeRecordsTelemetry) {
  if (!has_network_controllers()) GTEST_SKIP() << "no generated networks in this build";
  const RunResult r = run_episode(trot_episode("adaptive", 3.0));
  ASSERT_FALSE(r.series.empty());
  for (const TimeRecord& t : r.series) {
    ASSERT_TRUE(std::isfinite(t.friction_estimate));
    ASSERT_TRUE(std::isfinite(t.com_height_offset_m));
    // AdaptiveConfig: mu clamped to 0..2, offset rate-limited to 0.2 m/s from 0.
    EXPECT_GE(t.friction_estimate, 0.0f);
    EXPECT_LE(t.friction_estimate, 2.0f);
    EXPECT_LE(std::fabs(t.com_height_offset_m), 0.2 * t.t_s + 1e-4);
  }
  EXPECT_TRUE(std::isfinite(r.summary.com_height_change_m));
}

// summary.json: the friction estimate and the decision layer's CoM offset over the metrics
// window for adaptive (the time series' columns, summarised), null for policy; the inference
// mode actually used.
TEST(SimNetworks, SummaryCarriesTheDecisionLayerAndTheInferenceMode) {
  if (!has_network_controllers()) GTEST_SKIP() << "no generated networks in this build";
  RunConfig c = trot_episode("adaptive", 3.0);
  c.metrics.skip_s = 1.0;
  const RunResult r = run_episode(c);
  EXPECT_TRUE(r.estimates_friction);
  EXPECT_FALSE(r.float_inference);
  double sum = 0.0, com = 0.0;
  int n = 0;
  float last = 0.0f;
  for (const TimeRecord& t : r.series) {
    if (t.t_s <= c.metrics.skip_s + 1e-9) continue;
    sum += t.friction_estimate;
    com += t.com_height_offset_m;
    last = t.friction_estimate;
    ++n;
  }
  ASSERT_GT(n, 0);
  const nlohmann::json j = summary_json(c, r);
  EXPECT_EQ(j["float_inference"], false);
  ASSERT_TRUE(j["friction_estimate_mean"].is_number()) << j.dump(2);
  EXPECT_NEAR(j["friction_estimate_mean"].get<double>(), sum / n, 1e-5);
  EXPECT_NEAR(j["friction_estimate_last"].get<double>(), last, 1e-6);
  EXPECT_NEAR(j["decision_com_height_offset_m_mean"].get<double>(), com / n, 1e-6);
  const std::string table = format_summary_table(c, r);
  EXPECT_NE(table.find("float inference  no"), std::string::npos) << table;
  EXPECT_NE(table.find("friction est     mean "), std::string::npos) << table;

  c.controller = "policy";
  c.seconds = 1.0;
  c.metrics.skip_s = 0.5;  // the window must open for the table to print its figures
  const RunResult p = run_episode(c);
  EXPECT_FALSE(p.estimates_friction);
  const nlohmann::json jp = summary_json(c, p);
  EXPECT_TRUE(jp["friction_estimate_mean"].is_null());
  EXPECT_TRUE(jp["friction_estimate_last"].is_null());
  EXPECT_TRUE(jp["decision_com_height_offset_m_mean"].is_null());
  EXPECT_NE(format_summary_table(c, p).find("friction est     none"), std::string::npos);

  if (!has_float_inference()) return;
  c.controller = "adaptive";
  c.controller_options.float_inference = true;
  const RunResult f = run_episode(c);
  EXPECT_TRUE(f.float_inference);
  EXPECT_EQ(summary_json(c, f)["float_inference"], true);
  EXPECT_NE(format_summary_table(c, f).find("float inference  yes"), std::string::npos);
}

TEST(SimNetworks, PolicyHonoursComHeight) {
  if (!has_network_controllers()) GTEST_SKIP() << "no generated networks in this build";
  for (float h : {-0.08f, 0.0f, 0.05f}) {
    RunConfig c;
    c.controller = "policy";
    c.commands = trot_commands();
    c.controller_options.com_height_offset_m = h;
    c.seconds = 2.5;
    c.stop_on_fall = false;
    const RunResult r = run_episode(c);
    ASSERT_FALSE(r.series.empty());
    for (const TimeRecord& t : r.series) ASSERT_FLOAT_EQ(t.com_height_offset_m, h) << "at " << t.t_s << " s";
    EXPECT_NEAR(r.summary.com_height_change_m, h, 1e-6);
  }
}

TEST(SimNetworks, AdaptiveRejectsFixedComHeight) {
  if (!has_network_controllers()) GTEST_SKIP() << "no generated networks in this build";
  ControllerOptions opts;
  opts.com_height_offset_m = -0.05f;
  EXPECT_THROW(make_controller("adaptive", opts), std::invalid_argument);
}

// --command-accel and --estimate-tau reach the firmware's PolicyConfig and AdaptiveConfig.
TEST(SimNetworks, CommandAccelAndEstimateTauReachTheFirmware) {
  if (!has_network_controllers()) GTEST_SKIP() << "no generated networks in this build";
  auto first_policy_step_vx = [](const ControllerOptions& opts, const std::string& name) {
    World world(WorldConfig{});
    world.reset();
    auto owned = make_controller(name, opts);
    fw::Controller& c = owned->get();
    c.reset();
    fw::Commands k = trot_commands();
    k.vx_mps = 1.0f;
    fw::Actuation a;
    c.step(world.sensors(), k, a);
    return owned->policy_observation()[fw::PolicyObsLayout::kCommandVel];
  };
  for (const char* name : {"policy", "adaptive"}) {
    ControllerOptions opts;
    EXPECT_FLOAT_EQ(first_policy_step_vx(opts, name), fw::PolicyConfig{}.command_accel_mps2 * fw::Rates::kPolicyDt)
        << name;
    opts.command_accel_mps2 = 2.0f;
    EXPECT_FLOAT_EQ(first_policy_step_vx(opts, name), 2.0f * fw::Rates::kPolicyDt) << name;
    opts.command_accel_mps2 = 0.0f;  // steps: the command as given
    EXPECT_FLOAT_EQ(first_policy_step_vx(opts, name), 1.0f) << name;
    opts.command_accel_mps2 = -1.0f;
    EXPECT_THROW(make_controller(name, opts), std::invalid_argument) << name;
  }
  // tau 0: the telemetry's estimate is the network's raw output; the default low-pass differs.
  auto estimates = [](std::optional<float> tau) {
    RunConfig c = trot_episode("adaptive", 1.0);
    c.controller_options.estimate_filter_tau_s = tau;
    std::vector<float> mu;
    for (const TimeRecord& t : run_episode(c).series) mu.push_back(t.friction_estimate);
    return mu;
  };
  const std::vector<float> raw = estimates(0.0f), filtered = estimates(std::nullopt);
  ASSERT_EQ(raw.size(), filtered.size());
  EXPECT_NE(raw, filtered);
  EXPECT_EQ(filtered, estimates(fw::AdaptiveConfig{}.estimate_filter_tau_s));
  ControllerOptions opts;
  opts.estimate_filter_tau_s = 0.2f;
  EXPECT_THROW(make_controller("policy", opts), std::invalid_argument);  // no estimator there
  opts.estimate_filter_tau_s = -0.1f;
  EXPECT_THROW(make_controller("adaptive", opts), std::invalid_argument);
}

// --odometry-load-floor and --position-gain reach the firmware: under the learned gait (trot
// 1.0 m/s 3 Hz, mu 1.0, seed 2) the schedule-weighted odometry reads high (measured 1.185 for a
// true 1.010 m/s), the load floor brings it to the truth (1.011 for 1.016), and the position
// hold moves the command the policy sees. Means over t > 2 s of an 8 s run.
TEST(SimNetworks, OdometryLoadFloorAndPositionHoldReachTheFirmware) {
  if (!has_network_controllers()) GTEST_SKIP() << "no generated networks in this build";
  struct Means {
    double true_vx = 0.0, odo_vx = 0.0;
  };
  auto run = [](std::optional<float> floor_n, std::optional<float> gain) {
    RunConfig c = trot_episode("policy", 8.0);
    // The floor on the odometry the series logs (the loops' own), where there is one.
    c.controller_options.odometry_load_loops = floor_n.value_or(1.0f) > 0.0f;
    c.commands.vx_mps = 1.0f;
    c.commands.freq_hz = 3.0f;
    c.world.mu = 1.0f;
    c.world.combine = CombineMode::Multiply;
    c.world.seed = 2;
    c.world.randomisation.motor_strength_min = 0.9f;
    c.world.randomisation.motor_strength_max = 1.1f;
    c.controller_options.odometry_load_floor_n = floor_n;
    c.controller_options.position_gain = gain;
    const RunResult r = run_episode(c);
    Means m;
    int n = 0;
    for (const TimeRecord& t : r.series) {
      if (t.t_s <= 2.0) continue;
      m.true_vx += t.vel_yaw_mps[0];
      m.odo_vx += t.odometry_v_mps[0];
      ++n;
    }
    if (n > 0) {
      m.true_vx /= n;
      m.odo_vx /= n;
    }
    return std::make_pair(m, r);
  };
  const auto [schedule, r0] = run(0.0f, 0.0f);
  const auto [floored, r1] = run(20.0f, 0.0f);
  ASSERT_EQ(r0.summary.falls, 0);
  ASSERT_EQ(r1.summary.falls, 0);
  EXPECT_GT(schedule.odo_vx - schedule.true_vx, 0.1) << "the schedule odometry's bias, measured +0.175";
  EXPECT_NEAR(floored.odo_vx, floored.true_vx, 0.03);
  EXPECT_GT(floored.odo_vx, 0.8);
  // The hold changes the run (the command the policy sees), and a bad value is refused.
  const auto [held, r2] = run(20.0f, 1.0f);
  ASSERT_EQ(r2.series.size(), r1.series.size());
  EXPECT_NE(r2.series.back().base_pos_m[0], r1.series.back().base_pos_m[0]);
  ControllerOptions bad;
  bad.position_gain = -1.0f;
  EXPECT_THROW(make_controller("policy", bad), std::invalid_argument);
  bad.position_gain = std::nullopt;
  // The reach along the path goes up to the across-path limit, as quadfx-train checks it.
  bad.position_v_max_along_mps = fw::PolicyConfig{}.position_v_max_mps;
  EXPECT_NO_THROW(make_controller("policy", bad));
  bad.position_v_max_along_mps = fw::PolicyConfig{}.position_v_max_mps + 0.01f;
  EXPECT_THROW(make_controller("policy", bad), std::invalid_argument);
  bad.position_v_max_along_mps = std::nullopt;
  bad.odometry_load_floor_n = 500.0f;
  EXPECT_THROW(make_controller("policy", bad), std::invalid_argument);
  bad.odometry_load_floor_n = 0.0f;
  bad.odometry_load_loops = true;  // the floor on the loops without a floor: refused by name
  try {
    make_controller("policy", bad);
    ADD_FAILURE() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--odometry-load-loops"), std::string::npos) << e.what();
  }
}

// On ice the leg odometry reads the sliding feet as speed (1.0 m/s on mu 0.1: about 15 %
// fast), so a position hold free along the path slows the robot by as much; bounded there to
// 0.15 m/s (the default) it keeps 90 % of the commanded world progress. Trot 1.0 m/s 3 Hz,
// mu 0.1 multiply, motor strength 0.9 - 1.1, 20 s, seeds 1 - 3: measured 92.3 / 92.9 / 94.4 %
// against 86.4 / 87.8 / 89.2 % with the bound at 0.3 m/s (above the hold's reach: as before it).
TEST(SimNetworks, PositionHoldBoundAlongThePathKeepsTheProgressOnIce) {
  if (!has_network_controllers()) GTEST_SKIP() << "no generated networks in this build";
  auto progress = [](int seed, std::optional<float> along_max) {
    RunConfig c = trot_episode("policy", 20.0);
    c.commands.vx_mps = 1.0f;
    c.commands.freq_hz = 3.0f;
    c.world.mu = 0.1f;
    c.world.combine = CombineMode::Multiply;
    c.world.seed = static_cast<std::uint64_t>(seed);
    c.world.randomisation.motor_strength_min = 0.9f;
    c.world.randomisation.motor_strength_max = 1.1f;
    c.controller_options.position_v_max_along_mps = along_max;
    const RunResult r = run_episode(c);
    EXPECT_EQ(r.summary.falls, 0) << seed;
    return r.summary.progress_pct;
  };
  for (int seed = 1; seed <= 3; ++seed) {
    const double bounded = progress(seed, std::nullopt);
    const double free_along = progress(seed, 0.3f);
    EXPECT_GE(bounded, 90.0) << seed;
    EXPECT_LE(bounded, 110.0) << seed;
    EXPECT_GT(bounded - free_along, 3.0) << seed << ": " << bounded << " against " << free_along;
  }
}

// The load floor on the hold alone (the firmware's default): without the hold the run is the
// floorless one bit for bit (the reference gait's loops and the estimator input keep the
// schedule odometry), with it the hold integrates the load-weighted odometry (the run differs
// from the schedule odometry's hold); and the hold is on by default.
TEST(SimNetworks, OdometryLoadFloorForTheHoldAloneKeepsTheLoops) {
  if (!has_network_controllers()) GTEST_SKIP() << "no generated networks in this build";
  auto run = [](std::optional<float> floor_n, std::optional<float> gain) {
    RunConfig c = trot_episode("policy", 4.0);
    c.commands.vx_mps = 1.0f;
    c.commands.freq_hz = 3.0f;
    c.world.seed = 2;
    c.controller_options.odometry_load_floor_n = floor_n;
    c.controller_options.position_gain = gain;
    return run_episode(c);
  };
  const RunResult plain = run(0.0f, 0.0f);
  const RunResult split = run(std::nullopt, 0.0f);
  ASSERT_EQ(plain.series.size(), split.series.size());
  for (size_t i = 0; i < plain.series.size(); ++i) {
    ASSERT_EQ(plain.series[i].base_pos_m, split.series[i].base_pos_m) << i;
    ASSERT_EQ(plain.series[i].odometry_v_mps, split.series[i].odometry_v_mps) << i;
  }
  const RunResult held_schedule = run(0.0f, 1.0f);
  const RunResult held_split = run(std::nullopt, 1.0f);
  ASSERT_EQ(held_schedule.series.size(), held_split.series.size());
  EXPECT_NE(held_schedule.series.back().base_pos_m[0], held_split.series.back().base_pos_m[0]);
  const RunResult by_default = run(std::nullopt, std::nullopt);
  const RunResult explicit_hold = run(20.0f, 0.5f);
  ASSERT_EQ(by_default.series.size(), explicit_hold.series.size());
  EXPECT_EQ(by_default.series.back().base_pos_m, explicit_hold.series.back().base_pos_m);
  EXPECT_NE(by_default.series.back().base_pos_m[0], split.series.back().base_pos_m[0]);
}

TEST(SimNetworks, FloatWithoutWeightFilesIsAClearError) {
  if (!has_network_controllers()) GTEST_SKIP() << "no generated networks in this build";
  ControllerOptions opts;
  opts.float_inference = true;
  opts.weights_dir = "/nonexistent/quadfx-weights";
  for (const char* name : {"policy", "adaptive"}) {
    try {
      make_controller(name, opts);
      ADD_FAILURE() << name << ": expected an error";
    } catch (const std::exception& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("/nonexistent/quadfx-weights"), std::string::npos) << what;
      EXPECT_NE(what.find(".spec.json"), std::string::npos) << what;
    }
  }
}

// Per-output max abs error of the generated model against float on the calibration set.
std::vector<double> report_max_abs(const std::string& model) {
  const std::string path = default_weights_dir() + "/generated/" + model + ".report.json";
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  const nlohmann::json j = nlohmann::json::parse(in);
  return j.at("error").at("max_abs").get<std::vector<double>>();
}

// Fixed point drives the World; the float controller sees the same sensors in lockstep.
// Over the first policy steps the actions must agree within codegen's reported error (the
// observation contains the previous action, so a small margin covers that feedback).
TEST(SimNetworks, FloatAndFixedPointActionsAgreeWithinReport) {
  if (!has_network_controllers() || !has_float_inference()) GTEST_SKIP() << "--float not available in this build";
  const std::vector<double> tol = report_max_abs(deployed_policy_name());
  ASSERT_EQ(tol.size(), static_cast<std::size_t>(fw::kNumJoints));
  constexpr double kMargin = 2.0;
  constexpr int kPolicySteps = 25;

  ControllerOptions fixed_opts;
  fixed_opts.com_height_offset_m = 0.0f;
  ControllerOptions float_opts = fixed_opts;
  float_opts.float_inference = true;
  auto fixed = make_controller("policy", fixed_opts);
  auto flt = make_controller("policy", float_opts);
  ASSERT_FALSE(fixed->float_inference());
  ASSERT_TRUE(flt->float_inference());
  ASSERT_NE(fixed->policy_action(), nullptr);
  fixed->get().reset();
  flt->get().reset();

  World world(WorldConfig{});
  world.reset();
  const fw::Commands k = trot_commands();
  fw::Actuation a_fixed{}, a_float{};
  double worst_ratio = 0.0, worst_abs = 0.0;
  for (int i = 0; i < kPolicySteps * kDecimation; ++i) {
    const fw::Sensors s = world.sensors();
    fixed->get().step(s, k, a_fixed);
    flt->get().step(s, k, a_float);
    if (i % kDecimation == 0) {
      const float* af = fixed->policy_action();
      const float* ar = flt->policy_action();
      for (int j = 0; j < fw::kNumJoints; ++j) {
        const auto u = static_cast<std::size_t>(j);
        const double d = std::fabs(static_cast<double>(af[j]) - static_cast<double>(ar[j]));
        worst_abs = std::max(worst_abs, d);
        worst_ratio = std::max(worst_ratio, d / tol[u]);
        EXPECT_LE(d, kMargin * tol[u]) << "policy step " << i / kDecimation << " joint " << j << ": fixed " << af[j]
                                       << " float " << ar[j];
      }
    }
    world.apply(a_fixed);
    world.step();
  }
  RecordProperty("worst_abs_action_diff", std::to_string(worst_abs));
  RecordProperty("worst_ratio_to_report", std::to_string(worst_ratio));
  std::printf("fixed vs float policy actions over %d policy steps: worst |diff| %.3g, worst diff / report max_abs %.3g\n",
              kPolicySteps, worst_abs, worst_ratio);
}

// Adaptive: the friction estimate (estimator LSTM, clamped 0..2) of the two paths in lockstep.
// At the first policy step both estimators see the same input and must agree within the
// report. Afterwards the inputs differ (the estimator input holds the previous policy action,
// which differs by the policy's quantisation error) and the LSTM integrates that difference:
// the figures are printed and bounded loosely (0.05, half the 0.1 estimate target).
TEST(SimNetworks, AdaptiveFloatAndFixedPointEstimatesAgree) {
  if (!has_network_controllers() || !has_float_inference()) GTEST_SKIP() << "--float not available in this build";
  const std::vector<double> tol = report_max_abs(deployed_estimator_name());
  ASSERT_EQ(tol.size(), 1u);
  ControllerOptions fixed_opts;
  ControllerOptions float_opts;
  float_opts.float_inference = true;
  auto fixed = make_controller("adaptive", fixed_opts);
  auto flt = make_controller("adaptive", float_opts);
  ASSERT_TRUE(flt->float_inference());
  ASSERT_NE(fixed->estimator_input(), nullptr);
  fixed->get().reset();
  flt->get().reset();
  World world(WorldConfig{});
  world.reset();
  const fw::Commands k = trot_commands();
  fw::Actuation a_fixed{}, a_float{};
  double worst = 0.0, worst_input = 0.0;
  for (int i = 0; i < 25 * kDecimation; ++i) {
    const fw::Sensors s = world.sensors();
    fixed->get().step(s, k, a_fixed);
    flt->get().step(s, k, a_float);
    if (i % kDecimation == 0) {
      double din = 0.0;
      for (int j = 0; j < 49; ++j) {
        din = std::max(din, std::fabs(static_cast<double>(fixed->estimator_input()[j]) -
                                      static_cast<double>(flt->estimator_input()[j])));
      }
      worst_input = std::max(worst_input, din);
      const double d = std::fabs(static_cast<double>(fixed->get().telemetry().friction_estimate) -
                                 static_cast<double>(flt->get().telemetry().friction_estimate));
      worst = std::max(worst, d);
      if (i == 0) {
        EXPECT_EQ(din, 0.0) << "first policy step: the two estimators must see the same input";
        EXPECT_LE(d, tol[0] + 1e-6) << "first policy step";
      }
      EXPECT_LE(d, 0.05) << "policy step " << i / kDecimation << " (input diff " << din << ")";
    }
    world.apply(a_fixed);
    world.step();
  }
  std::printf("fixed vs float friction estimate over 25 policy steps: worst |diff| %.3g (report max_abs %.3g), "
              "worst estimator input diff %.3g\n",
              worst, tol[0], worst_input);
}

}  // namespace
}  // namespace quadfx::sim
