// Unit tests of the serial link: frame layouts, the streaming decoder (CRC and COBS:
// test_cobs_crc.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "quadfx/link/cobs.hpp"
#include "quadfx/link/crc32.hpp"
#include "quadfx/link/protocol.hpp"

namespace ql = quadfx::link;
namespace fw = quadfx::fw;

namespace {

ql::SensorFrame sample_sensor_frame() {
  ql::SensorFrame f;
  f.tick = 0x01020304u;
  f.flags = ql::kSensorFlagResetController;
  f.sensors.projected_gravity = {0.01f, -0.02f, -0.9997f};
  f.sensors.omega_body_rad_s = {0.1f, -0.2f, 0.3f};
  for (int i = 0; i < fw::kNumJoints; ++i) {
    f.sensors.q_rad[i] = 0.1f * static_cast<float>(i) - 0.5f;
    f.sensors.qd_rad_s[i] = -0.25f * static_cast<float>(i);
  }
  f.commands.vx_mps = 1.0f;
  f.commands.vy_mps = -0.1f;
  f.commands.wz_rad_s = 0.2f;
  f.commands.gait = fw::Gait::Bound;
  f.commands.freq_hz = 3.0f;
  f.commands.duty = 0.45f;
  f.commands.com_height_offset_m = -0.05f;
  f.commands.swing_height_m = 0.1f;
  f.commands.pitch_rad = 0.05f;
  f.gait_raw = static_cast<std::uint8_t>(fw::Gait::Bound);
  return f;
}

ql::ActuationFrame sample_actuation_frame() {
  ql::ActuationFrame f;
  f.tick = 77;
  f.sensor_seq = 0xBEEF;
  f.mode = ql::SafetyMode::Hold;
  f.flags = ql::kActuationFlagFresh;
  for (int i = 0; i < fw::kNumJoints; ++i) {
    f.actuation.q_des_rad[i] = 0.3f * static_cast<float>(i);
    f.actuation.qd_des_rad_s[i] = -0.1f * static_cast<float>(i);
    f.actuation.kp_nm_rad[i] = 20.0f;
    f.actuation.kd_nm_s_rad[i] = 0.5f;
    f.actuation.tau_ff_nm[i] = 1.5f - static_cast<float>(i);
  }
  for (std::size_t i = 0; i < f.counters.size(); ++i)
    f.counters[i] = static_cast<std::uint32_t>(i * 1000003u + 7u);
  return f;
}

std::vector<std::uint8_t> wire(const ql::SensorFrame& f, std::uint16_t seq) {
  std::vector<std::uint8_t> out(ql::kMaxWireSize);
  const std::size_t n = ql::encode(f, seq, out.data(), out.size());
  out.resize(n);
  return out;
}

struct Collected {
  std::vector<ql::FrameView> frames;
  std::vector<std::vector<std::uint8_t>> bodies;
  std::vector<ql::FrameDecoder::Result> errors;
};

Collected feed(ql::FrameDecoder& dec, const std::vector<std::uint8_t>& data) {
  Collected c;
  for (std::uint8_t b : data) {
    const auto r = dec.push(b);
    if (r == ql::FrameDecoder::Result::Frame) {
      c.frames.push_back(dec.frame());
      c.bodies.emplace_back(dec.frame().body, dec.frame().body + dec.frame().body_size);
    } else if (r != ql::FrameDecoder::Result::None) {
      c.errors.push_back(r);
    }
  }
  return c;
}

std::vector<std::uint8_t> feed_one_body(const std::vector<std::uint8_t>& w) {
  ql::FrameDecoder dec;
  const auto c = feed(dec, w);
  return c.bodies.empty() ? std::vector<std::uint8_t>{} : c.bodies.front();
}

}  // namespace


TEST(Protocol, SensorFrameLayoutIsLittleEndianAndFixed) {
  const auto f = sample_sensor_frame();
  const auto w = wire(f, 0x1234);
  ASSERT_GT(w.size(), 2u);
  EXPECT_EQ(w.front(), 0x00);
  EXPECT_EQ(w.back(), 0x00);
  std::vector<std::uint8_t> payload(ql::kMaxPayloadSize);
  const long n = ql::cobs_decode(w.data() + 1, w.size() - 2, payload.data(), payload.size());
  ASSERT_EQ(n, static_cast<long>(ql::kHeaderSize + ql::kSensorBodySize + ql::kCrcSize));
  EXPECT_EQ(payload[0], ql::kProtocolVersion);
  EXPECT_EQ(payload[1], static_cast<std::uint8_t>(ql::FrameType::Sensor));
  EXPECT_EQ(payload[2], 0x34);  // seq, little-endian
  EXPECT_EQ(payload[3], 0x12);
  const std::uint8_t* body = payload.data() + ql::kHeaderSize;
  EXPECT_EQ(body[0], 0x04);  // tick 0x01020304
  EXPECT_EQ(body[3], 0x01);
  EXPECT_EQ(body[4], ql::kSensorFlagResetController);
  // vx_mps = 1.0f = 0x3F800000 at body offset 125.
  EXPECT_EQ(body[125], 0x00);
  EXPECT_EQ(body[127], 0x80);
  EXPECT_EQ(body[128], 0x3F);
  EXPECT_EQ(body[137], static_cast<std::uint8_t>(fw::Gait::Bound));
  // CRC-32 over header+body, little-endian at the end.
  const std::size_t covered = static_cast<std::size_t>(n) - 4;
  const std::uint32_t crc = ql::crc32(payload.data(), covered);
  EXPECT_EQ(payload[covered], crc & 0xFFu);
  EXPECT_EQ(payload[covered + 3], crc >> 24);
}

TEST(Protocol, RoundTripEveryType) {
  ql::FrameDecoder dec;
  std::vector<std::uint8_t> stream;
  std::uint8_t buf[ql::kMaxWireSize];

  const auto s = sample_sensor_frame();
  std::size_t n = ql::encode(s, 10, buf, sizeof buf);
  stream.insert(stream.end(), buf, buf + n);
  ql::SyncFrame y{99, ql::kSyncFlagStop};
  n = ql::encode(y, 11, buf, sizeof buf);
  stream.insert(stream.end(), buf, buf + n);
  const auto a = sample_actuation_frame();
  n = ql::encode(a, 12, buf, sizeof buf);
  ASSERT_LE(n, ql::kMaxWireSize);
  stream.insert(stream.end(), buf, buf + n);
  ql::TelemetryFrame t;
  t.tick = 5;
  t.telemetry.foot_phase = {0.1f, 0.6f, 0.6f, 0.1f};
  t.telemetry.desired_contact = {1.0f, 0.0f, 0.0f, 1.0f};
  t.telemetry.com_height_offset_m = -0.061f;
  t.telemetry.friction_estimate = 0.05f;
  t.telemetry.policy_steps = 123456;
  for (std::size_t i = 0; i < t.stages.size(); ++i) t.stages[i] = static_cast<std::uint32_t>(100 * i + 1);
  for (int i = 0; i < fw::kNumJoints; ++i) t.trace.action[i] = 0.125f * static_cast<float>(i) - 1.0f;
  t.trace.observation_crc = 0xDEADBEEFu;
  t.trace.estimator_input_crc = 0x01234567u;
  n = ql::encode(t, 13, buf, sizeof buf);
  stream.insert(stream.end(), buf, buf + n);

  const auto c = feed(dec, stream);
  ASSERT_TRUE(c.errors.empty());
  ASSERT_EQ(c.frames.size(), 4u);
  EXPECT_EQ(c.frames[0].type, ql::FrameType::Sensor);
  EXPECT_EQ(c.frames[1].type, ql::FrameType::Sync);
  EXPECT_EQ(c.frames[2].type, ql::FrameType::Actuation);
  EXPECT_EQ(c.frames[3].type, ql::FrameType::Telemetry);
  EXPECT_EQ(c.frames[3].seq, 13);

  ql::SensorFrame s2;
  ASSERT_TRUE(ql::decode_body(c.bodies[0].data(), c.bodies[0].size(), s2));
  EXPECT_EQ(s2.tick, s.tick);
  EXPECT_EQ(s2.flags, s.flags);
  EXPECT_EQ(s2.sensors.projected_gravity, s.sensors.projected_gravity);
  EXPECT_EQ(s2.sensors.omega_body_rad_s, s.sensors.omega_body_rad_s);
  EXPECT_EQ(s2.sensors.q_rad, s.sensors.q_rad);
  EXPECT_EQ(s2.sensors.qd_rad_s, s.sensors.qd_rad_s);
  EXPECT_EQ(s2.commands.vx_mps, s.commands.vx_mps);
  EXPECT_EQ(s2.commands.vy_mps, s.commands.vy_mps);
  EXPECT_EQ(s2.commands.wz_rad_s, s.commands.wz_rad_s);
  EXPECT_EQ(s2.commands.gait, s.commands.gait);
  EXPECT_EQ(s2.commands.freq_hz, s.commands.freq_hz);
  EXPECT_EQ(s2.commands.duty, s.commands.duty);
  EXPECT_EQ(s2.commands.com_height_offset_m, s.commands.com_height_offset_m);
  EXPECT_EQ(s2.commands.swing_height_m, s.commands.swing_height_m);
  EXPECT_EQ(s2.commands.pitch_rad, s.commands.pitch_rad);

  ql::SyncFrame y2;
  ASSERT_TRUE(ql::decode_body(c.bodies[1].data(), c.bodies[1].size(), y2));
  EXPECT_EQ(y2.tick, 99u);
  EXPECT_EQ(y2.flags, ql::kSyncFlagStop);

  ql::ActuationFrame a2;
  ASSERT_TRUE(ql::decode_body(c.bodies[2].data(), c.bodies[2].size(), a2));
  EXPECT_EQ(a2.tick, a.tick);
  EXPECT_EQ(a2.sensor_seq, a.sensor_seq);
  EXPECT_EQ(a2.mode, a.mode);
  EXPECT_EQ(a2.flags, a.flags);
  EXPECT_EQ(a2.actuation.q_des_rad, a.actuation.q_des_rad);
  EXPECT_EQ(a2.actuation.qd_des_rad_s, a.actuation.qd_des_rad_s);
  EXPECT_EQ(a2.actuation.kp_nm_rad, a.actuation.kp_nm_rad);
  EXPECT_EQ(a2.actuation.kd_nm_s_rad, a.actuation.kd_nm_s_rad);
  EXPECT_EQ(a2.actuation.tau_ff_nm, a.actuation.tau_ff_nm);
  EXPECT_EQ(a2.counters, a.counters);

  ql::TelemetryFrame t2;
  ASSERT_TRUE(ql::decode_body(c.bodies[3].data(), c.bodies[3].size(), t2));
  EXPECT_EQ(t2.tick, t.tick);
  EXPECT_EQ(t2.telemetry.foot_phase, t.telemetry.foot_phase);
  EXPECT_EQ(t2.telemetry.desired_contact, t.telemetry.desired_contact);
  EXPECT_EQ(t2.telemetry.com_height_offset_m, t.telemetry.com_height_offset_m);
  EXPECT_EQ(t2.telemetry.friction_estimate, t.telemetry.friction_estimate);
  EXPECT_EQ(t2.telemetry.policy_steps, t.telemetry.policy_steps);
  EXPECT_EQ(t2.stages, t.stages);
  EXPECT_EQ(t2.trace.action, t.trace.action);
  EXPECT_EQ(t2.trace.observation_crc, t.trace.observation_crc);
  EXPECT_EQ(t2.trace.estimator_input_crc, t.trace.estimator_input_crc);

  EXPECT_EQ(dec.counters().frames_ok, 4u);
  EXPECT_EQ(dec.counters().seq_gaps, 0u);
  // Wrong-length bodies are refused by the typed decoders.
  EXPECT_FALSE(ql::decode_body(c.bodies[0].data(), c.bodies[0].size() - 1, s2));
  EXPECT_FALSE(ql::decode_body(c.bodies[1].data(), 3, y2));
}

TEST(Protocol, NanTravelsBitExact) {
  auto f = sample_sensor_frame();
  f.sensors.q_rad[5] = std::numeric_limits<float>::quiet_NaN();
  f.sensors.qd_rad_s[0] = -std::numeric_limits<float>::infinity();
  ql::FrameDecoder dec;
  const auto c = feed(dec, wire(f, 1));
  ASSERT_EQ(c.frames.size(), 1u);
  ql::SensorFrame g;
  ASSERT_TRUE(ql::decode_body(c.bodies[0].data(), c.bodies[0].size(), g));
  EXPECT_TRUE(std::isnan(g.sensors.q_rad[5]));
  EXPECT_TRUE(std::isinf(g.sensors.qd_rad_s[0]));
}

TEST(Protocol, UnknownGaitKeptRawForTheSupervisor) {
  auto f = sample_sensor_frame();
  f.commands.gait = static_cast<fw::Gait>(9);
  ql::FrameDecoder dec;
  const auto c = feed(dec, wire(f, 1));
  ASSERT_EQ(c.frames.size(), 1u);
  ql::SensorFrame g;
  ASSERT_TRUE(ql::decode_body(c.bodies[0].data(), c.bodies[0].size(), g));
  EXPECT_EQ(g.gait_raw, 9);
  EXPECT_EQ(g.commands.gait, fw::Gait::Trot);
}

TEST(Decoder, EverySingleBitFlipIsRejected) {
  const auto good = wire(sample_sensor_frame(), 42);
  std::size_t rejected = 0, accepted = 0;
  for (std::size_t i = 0; i < good.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      auto bad = good;
      bad[i] = static_cast<std::uint8_t>(bad[i] ^ (1u << bit));
      ql::FrameDecoder dec;
      const auto c = feed(dec, bad);
      // A flipped delimiter may leave the frame open; the following good frame closes the
      // garbage and must itself be accepted.
      const auto c2 = feed(dec, good);
      accepted += c.frames.size();
      if (c.frames.empty()) ++rejected;
      ASSERT_GE(c2.frames.size(), 1u) << "no resync after a flip at byte " << i << " bit " << bit;
      const auto expect = feed_one_body(good);
      EXPECT_EQ(c2.bodies.back(), expect);
    }
  }
  EXPECT_EQ(accepted, 0u);
  EXPECT_EQ(rejected, good.size() * 8);
}

TEST(Decoder, RandomMultiByteCorruptionNeverAccepted) {
  std::mt19937 rng(99);
  const auto good = wire(sample_sensor_frame(), 7);
  int accepted = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    auto bad = good;
    const int flips = 2 + static_cast<int>(rng() % 6);
    for (int k = 0; k < flips; ++k) {
      const std::size_t i = 1 + rng() % (bad.size() - 2);
      bad[i] = static_cast<std::uint8_t>(bad[i] ^ (1u << (rng() % 8)));
    }
    if (bad == good) continue;
    ql::FrameDecoder dec;
    accepted += static_cast<int>(feed(dec, bad).frames.size());
  }
  EXPECT_EQ(accepted, 0);
}

TEST(Decoder, ResyncsAfterGarbage) {
  std::mt19937 rng(5);
  ql::FrameDecoder dec;
  std::vector<std::uint8_t> stream;
  for (int k = 0; k < 50; ++k) {
    for (int g = 0; g < static_cast<int>(rng() % 40); ++g)
      stream.push_back(static_cast<std::uint8_t>(rng()));
    const auto w = wire(sample_sensor_frame(), static_cast<std::uint16_t>(k));
    stream.insert(stream.end(), w.begin(), w.end());
  }
  const auto c = feed(dec, stream);
  EXPECT_EQ(c.frames.size(), 50u);  // the leading delimiter ends the garbage every time
  EXPECT_EQ(dec.counters().frames_ok, 50u);
  EXPECT_EQ(dec.counters().seq_gaps, 0u);
}

TEST(Decoder, OverlongFrameDroppedThenResyncs) {
  ql::FrameDecoder dec;
  std::vector<std::uint8_t> stream(2000, 0x55);
  stream.insert(stream.begin(), 0x00);
  stream.push_back(0x00);
  const auto w = wire(sample_sensor_frame(), 3);
  stream.insert(stream.end(), w.begin(), w.end());
  const auto c = feed(dec, stream);
  ASSERT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(dec.counters().framing_errors, 1u);
}

TEST(Decoder, VersionAndTypeChecked) {
  // Hand-built payloads with a valid CRC but a wrong version / type / length.
  auto make = [](std::uint8_t version, std::uint8_t type, std::size_t body_len) {
    std::vector<std::uint8_t> p = {version, type, 0x01, 0x00};
    p.resize(4 + body_len, 0xAB);
    const std::uint32_t crc = ql::crc32(p.data(), p.size());
    for (int i = 0; i < 4; ++i) p.push_back(static_cast<std::uint8_t>(crc >> (8 * i)));
    std::vector<std::uint8_t> w(ql::cobs_max_encoded_size(p.size()) + 2);
    w[0] = 0;
    const std::size_t n = ql::cobs_encode(p.data(), p.size(), w.data() + 1, w.size() - 2);
    w[n + 1] = 0;
    w.resize(n + 2);
    return w;
  };
  ql::FrameDecoder dec;
  using R = ql::FrameDecoder::Result;
  auto c = feed(dec, make(2, 2, 5));
  ASSERT_EQ(c.errors.size(), 1u);
  EXPECT_EQ(c.errors[0], R::VersionError);
  c = feed(dec, make(1, 9, 5));
  ASSERT_EQ(c.errors.size(), 1u);
  EXPECT_EQ(c.errors[0], R::TypeError);
  c = feed(dec, make(1, 2, 6));  // Sync with a 6-byte body
  ASSERT_EQ(c.errors.size(), 1u);
  EXPECT_EQ(c.errors[0], R::TypeError);
  c = feed(dec, make(1, 2, 5));
  EXPECT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(dec.counters().version_errors, 1u);
  EXPECT_EQ(dec.counters().type_errors, 2u);
  // Too short to hold a header and a CRC.
  c = feed(dec, {0x00, 0x03, 0x01, 0x02, 0x00});
  ASSERT_EQ(c.errors.size(), 1u);
  EXPECT_EQ(c.errors[0], R::FramingError);
}

TEST(Decoder, SequenceGapsAndStaleCounted) {
  ql::FrameDecoder dec;
  std::vector<std::uint8_t> stream;
  const std::uint16_t seqs[] = {65533, 65534, 1, 2, 0, 2, 5};
  // 65534 -> 1 skips 65535 and 0 (2 gaps); 0 and 2 are stale; 2 -> 5 skips 3, 4.
  for (std::uint16_t s : seqs) {
    const auto w = wire(sample_sensor_frame(), s);
    stream.insert(stream.end(), w.begin(), w.end());
  }
  const auto c = feed(dec, stream);
  EXPECT_EQ(c.frames.size(), 7u);
  EXPECT_EQ(dec.counters().seq_gaps, 4u);
  EXPECT_EQ(dec.counters().seq_stale, 2u);
}

TEST(Decoder, TruncatedFrameCountedAsFramingError) {
  const auto w = wire(sample_sensor_frame(), 1);
  std::vector<std::uint8_t> cut(w.begin(), w.begin() + 40);
  cut.push_back(0x00);
  ql::FrameDecoder dec;
  const auto c = feed(dec, cut);
  EXPECT_TRUE(c.frames.empty());
  EXPECT_EQ(dec.counters().framing_errors + dec.counters().crc_errors, 1u);
}

#include "link_golden.hpp"

TEST(Golden, WireBytesPinnedForHostAndTarget) {
  std::uint8_t w[ql::kMaxWireSize];
  std::size_t n = ql::encode(ql::golden::sensor_frame(), ql::golden::kSensorSeq, w, sizeof w);
  EXPECT_EQ(n, ql::golden::kSensorWireSize);
  EXPECT_EQ(ql::crc32(w, n), ql::golden::kSensorWireCrc);
  n = ql::encode(ql::golden::actuation_frame(), ql::golden::kActuationSeq, w, sizeof w);
  EXPECT_EQ(n, ql::golden::kActuationWireSize);
  EXPECT_EQ(ql::crc32(w, n), ql::golden::kActuationWireCrc);
}

TEST(Decoder, BulkFeedEqualsBytewisePush) {
  std::mt19937 rng(77);
  std::vector<std::uint8_t> stream;
  for (int k = 0; k < 200; ++k) {
    auto w = wire(sample_sensor_frame(), static_cast<std::uint16_t>(k * 3));
    if (k % 7 == 0) w[5 + rng() % 50] ^= 0x04;
    if (k % 11 == 0) stream.insert(stream.end(), 300, 0x41);  // overlong garbage
    stream.insert(stream.end(), w.begin(), w.end());
  }
  ql::FrameDecoder a, b;
  std::vector<std::vector<std::uint8_t>> fa, fb;
  for (std::uint8_t x : stream)
    if (a.push(x) == ql::FrameDecoder::Result::Frame) fa.emplace_back(a.frame().body, a.frame().body + a.frame().body_size);
  for (std::size_t i = 0; i < stream.size();) {
    ql::FrameDecoder::Result r;
    const std::size_t chunk = std::min<std::size_t>(stream.size() - i, 1 + rng() % 97);
    const std::size_t used = b.feed(stream.data() + i, chunk, r);
    ASSERT_GT(used, 0u);
    i += used;
    if (r == ql::FrameDecoder::Result::Frame) fb.emplace_back(b.frame().body, b.frame().body + b.frame().body_size);
  }
  EXPECT_EQ(fa, fb);
  EXPECT_EQ(a.counters().frames_ok, b.counters().frames_ok);
  EXPECT_EQ(a.counters().crc_errors, b.counters().crc_errors);
  EXPECT_EQ(a.counters().framing_errors, b.counters().framing_errors);
  EXPECT_EQ(a.counters().seq_gaps, b.counters().seq_gaps);
  EXPECT_GT(a.counters().crc_errors + a.counters().framing_errors, 0u);
}
