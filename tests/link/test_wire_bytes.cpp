// The wire bytes of every frame type on fixed inputs, pinned in full: every field holds a
// value no other field holds, so a field written at the wrong offset, in the wrong order, in
// the wrong width or not at all changes the bytes; decoding the pinned bytes and encoding the
// result again gives the same bytes, so a field the decoder leaves out is caught too.
//
// The pinned bytes were recorded from the encoder that wrote each field by hand, before the
// frame layouts became field tables (protocol.cpp); they must never change without a new
// kProtocolVersion.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <string>

#include "quadfx/link/protocol.hpp"

namespace ql = quadfx::link;
namespace fw = quadfx::fw;

namespace {

// Distinct values: start, start + step, ... (exact in binary32 for the sizes used here).
template <std::size_t N>
void fill(std::array<float, N>& a, float start, float step) {
  for (std::size_t i = 0; i < N; ++i) a[i] = start + step * static_cast<float>(i);
}
template <std::size_t N>
void fill(std::array<std::uint32_t, N>& a, std::uint32_t start, std::uint32_t step) {
  for (std::size_t i = 0; i < N; ++i) a[i] = start + step * static_cast<std::uint32_t>(i);
}

ql::SensorFrame fixed_sensor() {
  ql::SensorFrame f;
  f.tick = 0xA1B2C3D4u;
  f.flags = ql::kSensorFlagResetController;
  fill(f.sensors.projected_gravity, 0.0625f, -0.03125f);
  fill(f.sensors.omega_body_rad_s, 0.75f, 0.125f);
  fill(f.sensors.q_rad, -1.25f, 0.1875f);
  fill(f.sensors.qd_rad_s, 3.5f, -0.4375f);
  f.commands.vx_mps = 1.375f;
  f.commands.vy_mps = -0.3125f;
  f.commands.wz_rad_s = 0.5625f;
  f.commands.gait = fw::Gait::Pace;
  f.gait_raw = static_cast<std::uint8_t>(fw::Gait::Pace);
  f.commands.freq_hz = 2.75f;
  f.commands.duty = 0.4375f;
  f.commands.com_height_offset_m = -0.046875f;
  f.commands.swing_height_m = 0.109375f;
  f.commands.pitch_rad = 0.015625f;
  return f;
}

ql::SyncFrame fixed_sync() { return ql::SyncFrame{0x00C0FFEEu, ql::kSyncFlagStop}; }

ql::ActuationFrame fixed_actuation() {
  ql::ActuationFrame f;
  f.tick = 0x11223344u;
  f.sensor_seq = 0xBEEFu;
  f.mode = ql::SafetyMode::Stance;
  f.flags = ql::kActuationFlagFresh | ql::kActuationFlagPolicyTick;
  fill(f.actuation.q_des_rad, -0.8125f, 0.15625f);
  fill(f.actuation.qd_des_rad_s, 0.25f, -0.0625f);
  fill(f.actuation.kp_nm_rad, 18.0f, 0.5f);
  fill(f.actuation.kd_nm_s_rad, 0.375f, 0.03125f);
  fill(f.actuation.tau_ff_nm, -5.5f, 0.875f);
  fill(f.counters, 0x01000007u, 0x00010203u);
  return f;
}

ql::TelemetryFrame fixed_telemetry() {
  ql::TelemetryFrame f;
  f.tick = 0x55667788u;
  fill(f.telemetry.foot_phase, 0.0390625f, 0.21875f);
  fill(f.telemetry.desired_contact, 0.9375f, -0.1875f);
  f.telemetry.com_height_offset_m = -0.0625f;
  f.telemetry.friction_estimate = 0.296875f;
  f.telemetry.policy_steps = 0x0BADF00Du;
  fill(f.stages, 0x00012345u, 0x00001111u);
  fill(f.trace.action, -1.4375f, 0.203125f);
  f.trace.observation_crc = 0xDEADBEEFu;
  f.trace.estimator_input_crc = 0x01234567u;
  return f;
}

std::string hex(const std::uint8_t* p, std::size_t n) {
  std::string s;
  char b[3];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(b, sizeof b, "%02x", p[i]);
    s += b;
  }
  return s;
}

template <typename Frame>
std::string wire_hex(const Frame& f, std::uint16_t seq) {
  std::uint8_t buf[ql::kMaxWireSize];
  const std::size_t n = ql::encode(f, seq, buf, sizeof buf);
  return hex(buf, n);
}

// Decodes a frame's wire bytes (one frame, delimiters included) into `out`.
template <typename Frame>
bool decode_wire(const std::string& wire_hex_bytes, Frame& out) {
  ql::FrameDecoder dec;
  for (std::size_t i = 0; i + 1 < wire_hex_bytes.size(); i += 2) {
    const auto byte = static_cast<std::uint8_t>(std::stoul(wire_hex_bytes.substr(i, 2), nullptr, 16));
    if (dec.push(byte) == ql::FrameDecoder::Result::Frame)
      return ql::decode_body(dec.frame().body, dec.frame().body_size, out);
  }
  return false;
}

// Recorded from the hand-written encoder (see the top of this file).
const char* const kSensorWire =
    "000a01010201d4c3b2a1010103803d0101023d010101010103403f0103603f0103803f0103a0bf010388bf01"
    "0360bf010330bf010102bf0103a0be010102be0103803d0103803e0103e03e0103203f0103503f0103604001"
    "0344400103284001030c400103e03f0103a83f0103603f0103e03e010101010103e0be010360bf0103a8bf01"
    "03b03f0103a0be0104103f02010330400103e03e010340bd0103e03d0107803c8fe1b17600";
const char* const kSyncWire =
    "00080102ffffeeffc00601f53fec6a00";
const char* const kActuationWire =
    "00040103fe0944332211efbe0403010350bf010328bf010102bf0103b0be010340be010102bd0101023e0103"
    "903e0103e03e0103183f0103403f0103683f0103803e0103403e0101023e0103803d01010101010380bd0101"
    "02be010340be010380be0103a0be0103c0be0103e0be01039041010394410103984101039c410103a0410103"
    "a4410103a8410103ac410103b0410103b4410103b8410103bc410103c03e0103d03e0103e03e0103f03e0101"
    "023f0103083f0103103f0103183f0103203f0103283f0103303f0103383f0103b0c0010394c0010370c00103"
    "38c0010102c0010390bf010380be0103203f0103c03f01031840010350400104844007016e010a0201010d04"
    "02011006030113080401160a0501190c06011c0e07011f1008012212090125140a0128160b012b180c012e1a"
    "0d01311c0e01341e0f01372010013a2211013d2412014026130143281401462a1501492c16014c2e17014f30"
    "18015232190155341a01c5dd353300";
const char* const kTelemetryWire =
    "000301040680887766550103203d0103843e0103f43e0103323f0103703f0103403f0103103f0103c03e0103"
    "80bd010a983e0df0ad0b45230104563401046745010478560104896701049a780104ab890104bc9a0104cdab"
    "01010103b8bf01039ebf010384bf010354bf010320bf0103d8be010360be010380bc0103403e0103c83e0103"
    "183f010f4c3fefbeadde6745230165c4db9100";

template <typename Frame>
void expect_pinned_and_round_trip(const Frame& f, std::uint16_t seq, const char* pinned) {
  const std::string ours = wire_hex(f, seq);
  EXPECT_EQ(ours, pinned) << "wire bytes changed";
  Frame back;
  ASSERT_TRUE(decode_wire(pinned, back));
  EXPECT_EQ(wire_hex(back, seq), pinned) << "a field the decoder does not restore";
}

}  // namespace

TEST(WireBytes, SensorPinnedAndRoundTrips) {
  expect_pinned_and_round_trip(fixed_sensor(), 0x0102, kSensorWire);
  ql::SensorFrame back;
  ASSERT_TRUE(decode_wire(kSensorWire, back));
  EXPECT_EQ(back.gait_raw, static_cast<std::uint8_t>(fw::Gait::Pace));
  EXPECT_EQ(back.commands.gait, fw::Gait::Pace);
  EXPECT_EQ(back.commands.pitch_rad, 0.015625f);
}

TEST(WireBytes, SyncPinnedAndRoundTrips) {
  expect_pinned_and_round_trip(fixed_sync(), 0xFFFF, kSyncWire);
}

TEST(WireBytes, ActuationPinnedAndRoundTrips) {
  expect_pinned_and_round_trip(fixed_actuation(), 0x00FE, kActuationWire);
  ql::ActuationFrame back;
  ASSERT_TRUE(decode_wire(kActuationWire, back));
  EXPECT_EQ(back.mode, ql::SafetyMode::Stance);
  EXPECT_EQ(back.counters.back(), 0x01000007u + 0x00010203u * (ql::kNumStatusCounters - 1));
}

TEST(WireBytes, TelemetryPinnedAndRoundTrips) {
  expect_pinned_and_round_trip(fixed_telemetry(), 0x8000, kTelemetryWire);
  ql::TelemetryFrame back;
  ASSERT_TRUE(decode_wire(kTelemetryWire, back));
  EXPECT_EQ(back.trace.estimator_input_crc, 0x01234567u);
}

// A mode byte beyond the last mode decodes as damping; a gait byte beyond the last gait keeps
// its raw value and decodes as trot (the supervisor rejects it).
TEST(WireBytes, OutOfRangeEnumsDecodeToTheirFallbacks) {
  ql::ActuationFrame a = fixed_actuation();
  a.mode = static_cast<ql::SafetyMode>(7);
  ql::ActuationFrame a2;
  ASSERT_TRUE(decode_wire(wire_hex(a, 1), a2));
  EXPECT_EQ(a2.mode, ql::SafetyMode::Damping);
  ql::SensorFrame s = fixed_sensor();
  s.commands.gait = static_cast<fw::Gait>(200);
  ql::SensorFrame s2;
  ASSERT_TRUE(decode_wire(wire_hex(s, 1), s2));
  EXPECT_EQ(s2.gait_raw, 200);
  EXPECT_EQ(s2.commands.gait, fw::Gait::Trot);
}
