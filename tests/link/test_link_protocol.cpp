// Unit tests of the serial link: CRC, COBS, frame layouts, the streaming decoder.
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

std::vector<std::uint8_t> bytes(const char* s) {
  return std::vector<std::uint8_t>(s, s + std::strlen(s));
}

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

TEST(Crc32, KnownAnswers) {
  const auto check = bytes("123456789");
  EXPECT_EQ(ql::crc32(check.data(), check.size()), 0xCBF43926u);
  EXPECT_EQ(ql::crc32(nullptr, 0), 0x00000000u);
  const auto fox = bytes("The quick brown fox jumps over the lazy dog");
  EXPECT_EQ(ql::crc32(fox.data(), fox.size()), 0x414FA339u);
  // Incremental update equals one-shot.
  std::uint32_t reg = ql::kCrc32Init;
  reg = ql::crc32_update(reg, check.data(), 4);
  reg = ql::crc32_update(reg, check.data() + 4, check.size() - 4);
  EXPECT_EQ(ql::crc32_final(reg), 0xCBF43926u);
  // The table is built at compile time and the CRC is usable in constant expressions.
  static constexpr std::uint8_t kCheck[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  static_assert(ql::crc32(kCheck, sizeof kCheck) == 0xCBF43926u);
}

TEST(Cobs, KnownVectors) {
  // Vectors from the COBS paper's description (worked by hand).
  struct Case {
    std::vector<std::uint8_t> in, out;
  };
  const std::vector<Case> cases = {
      {{}, {0x01}},
      {{0x00}, {0x01, 0x01}},
      {{0x00, 0x00}, {0x01, 0x01, 0x01}},
      {{0x11, 0x22, 0x00, 0x33}, {0x03, 0x11, 0x22, 0x02, 0x33}},
      {{0x11, 0x22, 0x33, 0x44}, {0x05, 0x11, 0x22, 0x33, 0x44}},
      {{0x11, 0x00, 0x00, 0x00}, {0x02, 0x11, 0x01, 0x01, 0x01}},
  };
  for (const auto& c : cases) {
    std::vector<std::uint8_t> enc(ql::cobs_max_encoded_size(c.in.size()));
    const std::size_t n = ql::cobs_encode(c.in.data(), c.in.size(), enc.data(), enc.size());
    enc.resize(n);
    EXPECT_EQ(enc, c.out);
    std::vector<std::uint8_t> dec(c.in.size() + 1);
    const long m = ql::cobs_decode(enc.data(), enc.size(), dec.data(), dec.size());
    ASSERT_EQ(m, static_cast<long>(c.in.size()));
    dec.resize(static_cast<std::size_t>(m));
    EXPECT_EQ(dec, c.in);
  }
}

TEST(Cobs, LongRunsAndRandomRoundTrip) {
  std::mt19937 rng(1234);
  for (std::size_t len : {253u, 254u, 255u, 508u, 600u}) {
    for (int zeros = 0; zeros < 2; ++zeros) {
      std::vector<std::uint8_t> in(len);
      for (auto& b : in) b = static_cast<std::uint8_t>(zeros ? rng() % 4 : 1 + rng() % 255);
      std::vector<std::uint8_t> enc(ql::cobs_max_encoded_size(len));
      const std::size_t n = ql::cobs_encode(in.data(), len, enc.data(), enc.size());
      ASSERT_GT(n, 0u);
      for (std::size_t i = 0; i < n; ++i) ASSERT_NE(enc[i], 0x00) << "zero in COBS output";
      std::vector<std::uint8_t> dec(len);
      ASSERT_EQ(ql::cobs_decode(enc.data(), n, dec.data(), dec.size()), static_cast<long>(len));
      EXPECT_EQ(dec, in);
      // The streaming decoder agrees.
      ql::CobsStreamDecoder<700> s;
      for (std::size_t i = 0; i < n; ++i)
        ASSERT_EQ(s.push(enc[i]), ql::CobsStreamDecoder<700>::Event::None);
      ASSERT_EQ(s.push(0x00), ql::CobsStreamDecoder<700>::Event::Frame);
      EXPECT_EQ(std::vector<std::uint8_t>(s.data(), s.data() + s.size()), in);
    }
  }
}

namespace {

// Byte-at-a-time references for the word-at-a-time code paths.
std::vector<std::uint8_t> reference_cobs_encode(const std::vector<std::uint8_t>& in) {
  std::vector<std::uint8_t> out(1, 0x00);
  std::size_t code_at = 0;
  std::uint8_t code = 1;
  for (std::uint8_t b : in) {
    if (b == 0x00) {
      out[code_at] = code;
      code_at = out.size();
      out.push_back(0x00);
      code = 1;
      continue;
    }
    out.push_back(b);
    if (++code == 0xFF) {
      out[code_at] = code;
      code_at = out.size();
      out.push_back(0x00);
      code = 1;
    }
  }
  out[code_at] = code;
  return out;
}

std::uint32_t reference_crc32(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
  }
  return c ^ 0xFFFFFFFFu;
}

// Random bytes with a given share of zeros, plus the patterns the link carries: zero words
// (counters, 0.0f), floats with two low zero bytes (1.0f, 40.0f), long zero-free runs.
std::vector<std::uint8_t> patterned_bytes(std::mt19937& rng, std::size_t len, int pattern) {
  std::vector<std::uint8_t> v(len);
  for (std::size_t i = 0; i < len; ++i) {
    const auto r = static_cast<std::uint32_t>(rng());
    switch (pattern % 6) {
      case 0: v[i] = static_cast<std::uint8_t>(1 + r % 255); break;      // no zero
      case 1: v[i] = static_cast<std::uint8_t>(r % 256); break;          // ~0.4% zeros
      case 2: v[i] = (r % 10 < 3) ? 0 : static_cast<std::uint8_t>(r >> 8); break;
      case 3: v[i] = (r % 10 < 8) ? 0 : static_cast<std::uint8_t>(1 + (r >> 8) % 255); break;
      case 4: v[i] = ((i / 4) % 3 == 0 || (i % 4 < 2 && r % 2)) ? 0 : 0x3F; break;
      default: v[i] = (i % 300 < 260) ? static_cast<std::uint8_t>(1 + r % 255) : 0; break;
    }
  }
  return v;
}

}  // namespace

TEST(Cobs, WordEncodeEqualsBytewiseReference) {
  std::mt19937 rng(99);
  std::vector<std::uint8_t> storage(1200);
  for (int pattern = 0; pattern < 6; ++pattern) {
    for (std::size_t len = 0; len < 700; len += (len < 40 ? 1 : 1 + rng() % 37)) {
      const auto in = patterned_bytes(rng, len, pattern);
      const auto expected = reference_cobs_encode(in);
      for (std::size_t offset : {0u, 1u, 3u}) {  // unaligned input and output
        std::copy(in.begin(), in.end(), storage.begin() + static_cast<long>(offset));
        std::vector<std::uint8_t> enc(ql::cobs_max_encoded_size(len) + offset);
        const std::size_t n = ql::cobs_encode(storage.data() + offset, len, enc.data() + offset,
                                              enc.size() - offset);
        ASSERT_EQ(n, expected.size()) << "pattern " << pattern << " len " << len;
        ASSERT_TRUE(std::equal(expected.begin(), expected.end(), enc.begin() + static_cast<long>(offset)))
            << "pattern " << pattern << " len " << len << " offset " << offset;
      }
    }
  }
  // Every 254-byte block boundary position relative to a word.
  for (std::size_t run = 250; run < 262; ++run) {
    for (std::size_t lead = 0; lead < 5; ++lead) {
      std::vector<std::uint8_t> in(lead, 0x00);
      in.insert(in.end(), run, 0x5A);
      in.push_back(0x00);
      in.insert(in.end(), run, 0xA5);
      std::vector<std::uint8_t> enc(ql::cobs_max_encoded_size(in.size()));
      const std::size_t n = ql::cobs_encode(in.data(), in.size(), enc.data(), enc.size());
      enc.resize(n);
      ASSERT_EQ(enc, reference_cobs_encode(in)) << "run " << run << " lead " << lead;
    }
  }
}

TEST(Cobs, StreamFeedEqualsPushAndDecode) {
  // feed() in random chunks (the word path) against push() byte by byte and cobs_decode(),
  // with 0xFF blocks, short blocks, frames at capacity and one byte over.
  std::mt19937 rng(5);
  constexpr std::size_t kCap = 600;
  for (int pattern = 0; pattern < 6; ++pattern) {
    for (std::size_t len : {0u, 1u, 3u, 4u, 5u, 7u, 8u, 63u, 253u, 254u, 255u, 256u, 508u, 599u, 600u, 601u}) {
      const auto in = patterned_bytes(rng, len, pattern);
      const auto enc = reference_cobs_encode(in);
      std::vector<std::uint8_t> stream(1, 0x00);
      stream.insert(stream.end(), enc.begin(), enc.end());
      stream.push_back(0x00);
      ql::CobsStreamDecoder<kCap> a;
      ql::CobsStreamDecoder<kCap>::Event ea = ql::CobsStreamDecoder<kCap>::Event::None;
      for (std::uint8_t b : stream) {
        const auto e = a.push(b);
        if (e != ql::CobsStreamDecoder<kCap>::Event::Empty) ea = e;
      }
      for (int trial = 0; trial < 4; ++trial) {
        ql::CobsStreamDecoder<kCap> b;
        ql::CobsStreamDecoder<kCap>::Event eb = ql::CobsStreamDecoder<kCap>::Event::None;
        const std::size_t offset = rng() % 4;  // unaligned source
        std::vector<std::uint8_t> buf(offset);
        buf.insert(buf.end(), stream.begin(), stream.end());
        for (std::size_t i = offset; i < buf.size();) {
          const std::size_t chunk = std::min<std::size_t>(buf.size() - i, 1 + rng() % (trial == 0 ? 3 : 400));
          ql::CobsStreamDecoder<kCap>::Event e;
          i += b.feed(buf.data() + i, chunk, e);
          if (e != ql::CobsStreamDecoder<kCap>::Event::None && e != ql::CobsStreamDecoder<kCap>::Event::Empty) eb = e;
        }
        ASSERT_EQ(eb, ea) << "pattern " << pattern << " len " << len;
        ASSERT_EQ(b.size(), a.size());
        ASSERT_TRUE(std::equal(a.data(), a.data() + a.size(), b.data()));
      }
      if (len <= kCap) {
        ASSERT_EQ(ea, ql::CobsStreamDecoder<kCap>::Event::Frame) << "pattern " << pattern << " len " << len;
        EXPECT_EQ(std::vector<std::uint8_t>(a.data(), a.data() + a.size()), in);
        std::vector<std::uint8_t> dec(len + 1);
        ASSERT_EQ(ql::cobs_decode(enc.data(), enc.size(), dec.data(), dec.size()), static_cast<long>(len));
        dec.resize(len);
        EXPECT_EQ(dec, in);
      } else {
        EXPECT_EQ(ea, ql::CobsStreamDecoder<kCap>::Event::Overflow);
      }
    }
  }
}

TEST(Crc32, WordPathEqualsBitwiseOnAnyAlignmentAndLength) {
  std::mt19937 rng(3);
  std::vector<std::uint8_t> buf(400);
  for (auto& b : buf) b = static_cast<std::uint8_t>(rng());
  for (std::size_t offset = 0; offset < 8; ++offset) {
    for (std::size_t len = 0; len < 80; ++len)
      ASSERT_EQ(ql::crc32(buf.data() + offset, len), reference_crc32(buf.data() + offset, len))
          << "offset " << offset << " len " << len;
    for (std::size_t len : {161u, 162u, 167u, 336u, 391u})
      ASSERT_EQ(ql::crc32(buf.data() + offset, len), reference_crc32(buf.data() + offset, len));
  }
  // Split updates at every point, odd pieces included.
  for (std::size_t cut = 0; cut <= 37; ++cut) {
    std::uint32_t reg = ql::crc32_update(ql::kCrc32Init, buf.data() + 1, cut);
    reg = ql::crc32_update(reg, buf.data() + 1 + cut, 37 - cut);
    ASSERT_EQ(ql::crc32_final(reg), reference_crc32(buf.data() + 1, 37));
  }
}

TEST(Cobs, EncodeRefusesSmallBuffer) {
  std::uint8_t in[10] = {1, 2, 3};
  std::uint8_t out[10];
  EXPECT_EQ(ql::cobs_encode(in, 10, out, 10), 0u);
  EXPECT_EQ(ql::cobs_decode(in, 3, out, 1), -1);  // 0x01 0x02 0x03: ends inside a block
}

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
