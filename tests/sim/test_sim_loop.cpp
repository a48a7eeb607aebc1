// One loop, two bridges: the simulator's in-process bridge (LoopBridge ->
// ControlLoop::run_period(sensors, commands, tick)) is the board's framed loop
// (Sensor + Sync frames -> ControlLoop::receive) bit for bit, and run_episode runs through it.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "quadfx/app/control_loop.hpp"
#if defined(QUADFX_TEST_HAVE_HIL)
#include "quadfx/hil/hil.hpp"
#endif
#include "quadfx/link/protocol.hpp"
#include "quadfx/sim/controllers.hpp"
#include "quadfx/sim/loop_bridge.hpp"
#include "quadfx/sim/run.hpp"
#include "quadfx/sim/world.hpp"

namespace quadfx::sim {
namespace {

using link::StatusCounter;

void discard(void*, const std::uint8_t*, std::size_t) {}

bool same_bits(const fw::Actuation& a, const fw::Actuation& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

std::vector<std::string> controllers() {
  std::vector<std::string> names;
  if (has_reference_controller()) names.push_back("reference");
  if (has_network_controllers()) {
    names.push_back("policy");
    names.push_back("adaptive");
  }
  return names;
}

fw::Commands trot(float vx) {
  fw::Commands k;
  k.vx_mps = vx;
  k.freq_hz = 3.0f;
  return k;
}

TEST(SimLoop, InProcessBridgeIsTheFramedLoopBitForBit) {
  for (const std::string& name : controllers()) {
    World world(WorldConfig{});
    world.reset();
    auto direct_ctl = make_controller(name, ControllerOptions{});
    auto framed_ctl = make_controller(name, ControllerOptions{});
    LoopBridge direct(direct_ctl->get(), fw::kGo1);
    app::ControlLoop framed(framed_ctl->get(), fw::kGo1, discard, nullptr);
    // 1.0 m/s, then a command beyond the supervisor's vx range (clamped on both paths).
    std::uint16_t seq = 0;
    std::uint8_t wire[2 * link::kMaxWireSize];
    for (std::uint32_t tick = 1; tick <= 600; ++tick) {
      const fw::Commands k = trot(tick < 400 ? 1.0f : 5.0f);
      const fw::Sensors s = world.sensors();
      const fw::Actuation a = direct.step(s, k);
      link::SensorFrame sf;
      sf.tick = tick;
      sf.sensors = s;
      sf.commands = k;
      sf.gait_raw = static_cast<std::uint8_t>(k.gait);
      std::size_t n = link::encode(sf, seq++, wire, sizeof wire);
      n += link::encode(link::SyncFrame{tick, 0}, seq++, wire + n, sizeof wire - n);
      framed.receive(wire, n);
      ASSERT_TRUE(same_bits(a, framed.last_output().actuation)) << name << " tick " << tick;
      ASSERT_EQ(direct.loop().mode(), framed.mode()) << name << " tick " << tick;
      ASSERT_EQ(direct.telemetry().policy_steps, framed.last_telemetry().telemetry.policy_steps) << name;
      ASSERT_EQ(direct.telemetry().friction_estimate, framed.last_telemetry().telemetry.friction_estimate) << name;
      world.apply(a);
      world.step();
    }
    for (StatusCounter c : {StatusCounter::Periods, StatusCounter::Steps, StatusCounter::CommandClamps,
                            StatusCounter::TorqueClamps, StatusCounter::PositionClamps, StatusCounter::MissedPeriods}) {
      EXPECT_EQ(direct.loop().counter(c), framed.counter(c)) << name << " " << link::status_counter_name(c);
    }
    EXPECT_EQ(direct.loop().counter(StatusCounter::Periods), 600u) << name;
    EXPECT_EQ(direct.loop().counter(StatusCounter::CommandClamps), 201u) << name << ": vx 5 clamped on ticks 400 - 600";
  }
}

// The bridge is the supervisor's: a rejected sensor frame holds, then fails safe, and no
// controller step runs on it.
TEST(SimLoop, BridgeRejectsNonFiniteSensors) {
  auto ctl = make_controller("stand", ControllerOptions{});
  LoopBridge bridge(ctl->get(), fw::kGo1);
  World world(WorldConfig{});
  world.reset();
  bridge.step(world.sensors(), fw::Commands{});
  EXPECT_EQ(bridge.loop().mode(), link::SafetyMode::Run);
  fw::Sensors bad = world.sensors();
  bad.q_rad[3] = std::nanf("");
  for (int k = 0; k < 5; ++k) bridge.step(bad, fw::Commands{});
  EXPECT_EQ(bridge.loop().counter(StatusCounter::SensorNanRejects), 5u);
  EXPECT_NE(bridge.loop().mode(), link::SafetyMode::Run);
  bridge.reset();
  EXPECT_EQ(bridge.loop().mode(), link::SafetyMode::Boot);
  EXPECT_EQ(bridge.loop().counter(StatusCounter::Periods), 0u);
}

// quadfx-sim run's episodes are periods of the board's loop: one loop period, one controller
// step per control period (fails if run_episode steps a controller by itself).
TEST(SimLoop, RunEpisodeRunsEveryPeriodThroughTheLoop) {
  const std::string name = has_network_controllers() ? "adaptive" : "stand";
  RunConfig c;
  c.controller = name;
  c.commands = trot(1.0f);
  c.seconds = 1.0;
  c.record = false;
  const RunResult r = run_episode(c);
  EXPECT_EQ(r.supervisor_counters[static_cast<std::size_t>(StatusCounter::Periods)], 200u);
  EXPECT_EQ(r.supervisor_counters[static_cast<std::size_t>(StatusCounter::Steps)], 200u);
  EXPECT_EQ(r.supervisor_counters[static_cast<std::size_t>(StatusCounter::MissedPeriods)], 0u);
}

#if defined(QUADFX_TEST_HAVE_HIL)
// The two bridges give one result: quadfx-sim run (in process) and quadfx-sim hil on the host
// board (the same loop behind the UART protocol, frames and all) record the same episode.
TEST(SimLoop, SimulatorAndHostHilRecordTheSameEpisode) {
  if (!has_network_controllers()) GTEST_SKIP() << "no trained networks in this build";
  hil::HilOptions h;
  h.board = "host";
  h.controller = "adaptive";
  h.run.controller = "adaptive";
  h.run.commands = trot(1.0f);
  h.run.seconds = 3.0;
  h.run.world.combine = CombineMode::Multiply;
  h.run.world.mu = 0.3f;
  const hil::HilResult via_link = hil::run_hil(h);
  const RunResult in_process = run_episode(h.run);
  ASSERT_EQ(via_link.run.series.size(), in_process.series.size());
  for (std::size_t k = 0; k < in_process.series.size(); ++k) {
    const TimeRecord &a = in_process.series[k], &b = via_link.run.series[k];
    ASSERT_EQ(a.base_pos_m, b.base_pos_m) << "period " << k;
    ASSERT_EQ(a.friction_estimate, b.friction_estimate) << "period " << k;
    ASSERT_EQ(a.com_height_offset_m, b.com_height_offset_m) << "period " << k;
  }
  EXPECT_EQ(in_process.summary.speed_mps, via_link.run.summary.speed_mps);
  EXPECT_EQ(in_process.summary.slip_cm_mean, via_link.run.summary.slip_cm_mean);
}
#endif

}  // namespace
}  // namespace quadfx::sim
