// The control loop's test fixture: a fake controller, the wire between host and board, and
// the loop under test (test_control_loop.cpp, test_control_loop_frames.cpp).
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "quadfx/app/control_loop.hpp"
#include "quadfx/app/safety.hpp"
#include "quadfx/fw/robot.hpp"

namespace ql = quadfx::link;
namespace fw = quadfx::fw;
namespace app = quadfx::app;
using ql::SafetyMode;
using ql::StatusCounter;

namespace control_loop_test {

/// A controller that reports what it was given and outputs a configurable command.
class FakeController final : public fw::Controller {
 public:
  void reset() noexcept override {
    ++resets;
    steps = 0;
    telemetry_ = fw::Telemetry{};
  }
  void step(const fw::Sensors& s, const fw::Commands& c, fw::Actuation& out) noexcept override {
    ++steps;
    ++total_steps;
    last_sensors = s;
    last_commands = c;
    if (steps % fw::Rates::kDecimation == 1) ++telemetry_.policy_steps;
    for (int j = 0; j < fw::kNumJoints; ++j) {
      out.q_des_rad[j] = s.q_rad[j] + q_offset_rad;
      out.qd_des_rad_s[j] = 0.0f;
      out.kp_nm_rad[j] = kp;
      out.kd_nm_s_rad[j] = 0.5f;
      out.tau_ff_nm[j] = tau_ff;
    }
    if (emit_nan) out.q_des_rad[3] = std::numeric_limits<float>::quiet_NaN();
  }
  const fw::Telemetry& telemetry() const noexcept override { return telemetry_; }

  int resets = 0, steps = 0, total_steps = 0;
  fw::Sensors last_sensors{};
  fw::Commands last_commands{};
  float q_offset_rad = 0.01f;
  float kp = 20.0f;
  float tau_ff = 0.0f;
  bool emit_nan = false;

 private:
  fw::Telemetry telemetry_{};
};

struct Wire {
  std::vector<std::uint8_t> bytes;
  static void tx(void* ctx, const std::uint8_t* d, std::size_t n) {
    auto* w = static_cast<Wire*>(ctx);
    w->bytes.insert(w->bytes.end(), d, d + n);
  }
  /// Decodes everything sent so far; returns the actuation frames, clears the buffer.
  std::vector<ql::ActuationFrame> actuations(std::vector<ql::TelemetryFrame>* tel = nullptr) {
    std::vector<ql::ActuationFrame> out;
    for (std::uint8_t b : bytes) {
      if (dec.push(b) != ql::FrameDecoder::Result::Frame) continue;
      const auto& f = dec.frame();
      if (f.type == ql::FrameType::Actuation) {
        ql::ActuationFrame a;
        EXPECT_TRUE(ql::decode_body(f.body, f.body_size, a));
        out.push_back(a);
      } else if (f.type == ql::FrameType::Telemetry && tel) {
        ql::TelemetryFrame t;
        EXPECT_TRUE(ql::decode_body(f.body, f.body_size, t));
        tel->push_back(t);
      }
    }
    bytes.clear();
    return out;
  }
  ql::FrameDecoder dec;
};

inline fw::Sensors standing() {
  fw::Sensors s;
  s.q_rad = fw::kGo1.default_q_rad;
  return s;
}

class Host {
 public:
  /// Encodes a sensor frame (optionally) and the sync for `tick`, feeds them to the loop.
  void period(app::ControlLoop& loop, std::uint32_t tick, const fw::Sensors* s,
              const fw::Commands& c = fw::Commands{}, std::uint8_t flags = 0) {
    std::uint8_t buf[ql::kMaxWireSize];
    if (s) {
      ql::SensorFrame f;
      f.tick = tick;
      f.flags = flags;
      f.sensors = *s;
      f.commands = c;
      const std::size_t n = ql::encode(f, seq++, buf, sizeof buf);
      loop.receive(buf, n);
    }
    const std::size_t n = ql::encode(ql::SyncFrame{tick}, seq++, buf, sizeof buf);
    loop.receive(buf, n);
  }
  std::uint16_t seq = 0;
};

/// Two valid frames to leave boot / damping (hysteresis), so the tests can tell 1 from 2.
/// Without the stance rung and the recovery blend: the watchdog's hold / damping alone.
inline app::LoopConfig two_frame_recovery() {
  app::LoopConfig c;
  c.safety.valid_periods_to_run = 2;
  c.safety.stance_max_periods = 0;
  c.safety.recovery_blend_periods = 0;
  return c;
}

struct ControlLoopTest : ::testing::Test {
  FakeController ctrl;
  Wire wire;
  app::ControlLoop loop{ctrl, fw::kGo1, &Wire::tx, &wire, two_frame_recovery()};
  Host host;
  fw::Sensors s = standing();
  std::uint32_t tick = 0;

  void valid(int n, const fw::Commands& c = fw::Commands{}) {
    for (int i = 0; i < n; ++i) host.period(loop, ++tick, &s, c);
  }
  void missed(int n) {
    for (int i = 0; i < n; ++i) host.period(loop, ++tick, nullptr);
  }
};

inline bool is_damping(const fw::Actuation& a, float kd) {
  for (int j = 0; j < fw::kNumJoints; ++j)
    if (a.kp_nm_rad[j] != 0.0f || a.kd_nm_s_rad[j] != kd || a.tau_ff_nm[j] != 0.0f ||
        a.qd_des_rad_s[j] != 0.0f)
      return false;
  return true;
}

}  // namespace control_loop_test
