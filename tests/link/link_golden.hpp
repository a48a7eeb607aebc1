// Golden link vectors shared by the host unit tests and the on-board target test: the same
// frames must encode to the same bytes on x86 and on Cortex-M (CRC-32 of the wire bytes and
// their length are pinned here).
#pragma once

#include <cstddef>
#include <cstdint>

#include "quadfx/link/protocol.hpp"

namespace quadfx::link::golden {

inline SensorFrame sensor_frame() noexcept {
  SensorFrame f;
  f.tick = 123456u;
  f.flags = 0;
  f.sensors.projected_gravity = {0.015625f, -0.03125f, -0.99951171875f};
  f.sensors.omega_body_rad_s = {0.5f, -0.25f, 0.125f};
  for (int i = 0; i < fw::kNumJoints; ++i) {
    f.sensors.q_rad[static_cast<unsigned>(i)] = fw::kGo1.default_q_rad[static_cast<unsigned>(i)] + 0.0625f * static_cast<float>(i % 3);
    f.sensors.qd_rad_s[static_cast<unsigned>(i)] = -1.5f + 0.25f * static_cast<float>(i);
  }
  f.commands.vx_mps = 1.0f;
  f.commands.gait = fw::Gait::Trot;
  f.gait_raw = static_cast<std::uint8_t>(fw::Gait::Trot);
  return f;
}

inline ActuationFrame actuation_frame() noexcept {
  ActuationFrame f;
  f.tick = 123456u;
  f.sensor_seq = 0x0100;  // a zero byte inside: exercises COBS
  f.mode = SafetyMode::Run;
  f.flags = kActuationFlagFresh | kActuationFlagPolicyTick;
  for (int i = 0; i < fw::kNumJoints; ++i) {
    const auto u = static_cast<unsigned>(i);
    f.actuation.q_des_rad[u] = fw::kGo1.default_q_rad[u];
    f.actuation.kp_nm_rad[u] = 40.0f;
    f.actuation.kd_nm_s_rad[u] = 1.0f;
    f.actuation.tau_ff_nm[u] = 0.5f * static_cast<float>(i) - 3.0f;
  }
  for (std::size_t i = 0; i < f.counters.size(); ++i) f.counters[i] = static_cast<std::uint32_t>(i * 3u);
  return f;
}

inline constexpr std::uint16_t kSensorSeq = 0x00FF;
inline constexpr std::uint16_t kActuationSeq = 0x1234;
// Pinned from the host build; the target test checks the same numbers.
inline constexpr std::size_t kSensorWireSize = 169;
inline constexpr std::uint32_t kSensorWireCrc = 0x0FB66436u;
inline constexpr std::size_t kActuationWireSize = 367;  // 27 status counters
inline constexpr std::uint32_t kActuationWireCrc = 0x8CEE9A92u;

}  // namespace quadfx::link::golden
