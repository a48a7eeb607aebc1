#include "quadfx/link/protocol.hpp"

#include <cstring>

#include "quadfx/link/crc32.hpp"
#include "quadfx/link/words.hpp"

namespace quadfx::link {

namespace {

// ---- little-endian field writer / reader over a bounded buffer

// The layouts are written and read through a moving pointer (post-increment stores and
// loads); f32 arrays word by word. On little-endian targets a u32 / f32 is one unaligned
// load or store (ARMv7-M and x86 allow them), elsewhere byte by byte.
class Writer {
 public:
  explicit Writer(std::uint8_t* buf) noexcept : begin_(buf), p_(buf) {}
  void u8(std::uint8_t v) noexcept { *p_++ = v; }
  void u16(std::uint16_t v) noexcept {
    u8(static_cast<std::uint8_t>(v & 0xFFu));
    u8(static_cast<std::uint8_t>(v >> 8));
  }
  void u32(std::uint32_t v) noexcept {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    std::memcpy(p_, &v, 4);  // the value's bytes are already in wire order
    p_ += 4;
#else
    for (int i = 0; i < 4; ++i) u8(static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFu));
#endif
  }
  void f32(float v) noexcept {
    std::uint32_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    u32(bits);
  }
  template <std::size_t N>
  void f32s(const std::array<float, N>& v) noexcept {
    for (float x : v) f32(x);
  }
  template <std::size_t N>
  void u32s(const std::array<std::uint32_t, N>& v) noexcept {
    for (std::uint32_t x : v) u32(x);
  }
  std::size_t size() const noexcept { return static_cast<std::size_t>(p_ - begin_); }

 private:
  std::uint8_t* begin_;
  std::uint8_t* p_;
};

class Reader {
 public:
  explicit Reader(const std::uint8_t* buf) noexcept : p_(buf) {}
  std::uint8_t u8() noexcept { return *p_++; }
  std::uint16_t u16() noexcept {
    const std::uint16_t lo = u8();
    const std::uint16_t hi = u8();
    return static_cast<std::uint16_t>(lo | (hi << 8));
  }
  std::uint32_t u32() noexcept {
    const std::uint32_t v = detail::load_le32(p_);
    p_ += 4;
    return v;
  }
  float f32() noexcept {
    const std::uint32_t bits = u32();
    float v = 0.0f;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  template <std::size_t N>
  void f32s(std::array<float, N>& v) noexcept {
    for (float& x : v) x = f32();
  }
  template <std::size_t N>
  void u32s(std::array<std::uint32_t, N>& v) noexcept {
    for (std::uint32_t& x : v) x = u32();
  }

 private:
  const std::uint8_t* p_;
};

// Header + body (+ CRC) into a payload scratch, then COBS with both delimiters into `out`.
template <typename WriteBody>
std::size_t finish(FrameType type, std::uint16_t seq, std::size_t body_len, WriteBody&& write_body,
                   std::uint8_t* out, std::size_t capacity) noexcept {
  alignas(4) std::uint8_t payload[kMaxPayloadSize];  // aligned: the CRC reads it in words
  Writer w(payload);
  w.u8(kProtocolVersion);
  w.u8(static_cast<std::uint8_t>(type));
  w.u16(seq);
  write_body(w);
  if (w.size() != kHeaderSize + body_len) return 0;  // layout bug: caught by the unit tests
  w.u32(crc32(payload, w.size()));
  const std::size_t payload_len = w.size();
  if (capacity < cobs_max_encoded_size(payload_len) + 2) return 0;
  out[0] = 0x00u;
  const std::size_t n = cobs_encode(payload, payload_len, out + 1, capacity - 2);
  if (n == 0) return 0;
  out[n + 1] = 0x00u;
  return n + 2;
}

}  // namespace

std::size_t body_size(FrameType type) noexcept {
  switch (type) {
    case FrameType::Sensor: return kSensorBodySize;
    case FrameType::Sync: return kSyncBodySize;
    case FrameType::Actuation: return kActuationBodySize;
    case FrameType::Telemetry: return kTelemetryBodySize;
  }
  return 0;
}

std::size_t encode(const SensorFrame& f, std::uint16_t seq, std::uint8_t* out,
                   std::size_t capacity) noexcept {
  return finish(
      FrameType::Sensor, seq, kSensorBodySize,
      [&f](Writer& w) {
        w.u32(f.tick);
        w.u8(f.flags);
        w.f32s(f.sensors.projected_gravity);
        w.f32s(f.sensors.omega_body_rad_s);
        w.f32s(f.sensors.q_rad);
        w.f32s(f.sensors.qd_rad_s);
        const fw::Commands& c = f.commands;
        w.f32(c.vx_mps);
        w.f32(c.vy_mps);
        w.f32(c.wz_rad_s);
        w.u8(static_cast<std::uint8_t>(c.gait));
        w.f32(c.freq_hz);
        w.f32(c.duty);
        w.f32(c.com_height_offset_m);
        w.f32(c.swing_height_m);
        w.f32(c.pitch_rad);
      },
      out, capacity);
}

std::size_t encode(const SyncFrame& f, std::uint16_t seq, std::uint8_t* out,
                   std::size_t capacity) noexcept {
  return finish(
      FrameType::Sync, seq, kSyncBodySize,
      [&f](Writer& w) {
        w.u32(f.tick);
        w.u8(f.flags);
      },
      out, capacity);
}

std::size_t encode(const ActuationFrame& f, std::uint16_t seq, std::uint8_t* out,
                   std::size_t capacity) noexcept {
  return finish(
      FrameType::Actuation, seq, kActuationBodySize,
      [&f](Writer& w) {
        w.u32(f.tick);
        w.u16(f.sensor_seq);
        w.u8(static_cast<std::uint8_t>(f.mode));
        w.u8(f.flags);
        w.f32s(f.actuation.q_des_rad);
        w.f32s(f.actuation.qd_des_rad_s);
        w.f32s(f.actuation.kp_nm_rad);
        w.f32s(f.actuation.kd_nm_s_rad);
        w.f32s(f.actuation.tau_ff_nm);
        w.u32s(f.counters);
      },
      out, capacity);
}

std::size_t encode(const TelemetryFrame& f, std::uint16_t seq, std::uint8_t* out,
                   std::size_t capacity) noexcept {
  return finish(
      FrameType::Telemetry, seq, kTelemetryBodySize,
      [&f](Writer& w) {
        w.u32(f.tick);
        w.f32s(f.telemetry.foot_phase);
        w.f32s(f.telemetry.desired_contact);
        w.f32(f.telemetry.com_height_offset_m);
        w.f32(f.telemetry.friction_estimate);
        w.u32(f.telemetry.policy_steps);
        w.u32s(f.stages);
        w.f32s(f.trace.action);
        w.u32(f.trace.observation_crc);
        w.u32(f.trace.estimator_input_crc);
      },
      out, capacity);
}

bool decode_body(const std::uint8_t* body, std::size_t size, SensorFrame& out) noexcept {
  if (size != kSensorBodySize) return false;
  Reader r(body);
  out.tick = r.u32();
  out.flags = r.u8();
  r.f32s(out.sensors.projected_gravity);
  r.f32s(out.sensors.omega_body_rad_s);
  r.f32s(out.sensors.q_rad);
  r.f32s(out.sensors.qd_rad_s);
  fw::Commands& c = out.commands;
  c.vx_mps = r.f32();
  c.vy_mps = r.f32();
  c.wz_rad_s = r.f32();
  out.gait_raw = r.u8();
  c.gait = out.gait_raw < fw::kNumGaits ? static_cast<fw::Gait>(out.gait_raw) : fw::Gait::Trot;
  c.freq_hz = r.f32();
  c.duty = r.f32();
  c.com_height_offset_m = r.f32();
  c.swing_height_m = r.f32();
  c.pitch_rad = r.f32();
  return true;
}

bool decode_body(const std::uint8_t* body, std::size_t size, SyncFrame& out) noexcept {
  if (size != kSyncBodySize) return false;
  Reader r(body);
  out.tick = r.u32();
  out.flags = r.u8();
  return true;
}

bool decode_body(const std::uint8_t* body, std::size_t size, ActuationFrame& out) noexcept {
  if (size != kActuationBodySize) return false;
  Reader r(body);
  out.tick = r.u32();
  out.sensor_seq = r.u16();
  const std::uint8_t mode = r.u8();
  out.mode = mode <= static_cast<std::uint8_t>(app::kLastSafetyMode) ? static_cast<SafetyMode>(mode)
                                                                     : SafetyMode::Damping;
  out.flags = r.u8();
  r.f32s(out.actuation.q_des_rad);
  r.f32s(out.actuation.qd_des_rad_s);
  r.f32s(out.actuation.kp_nm_rad);
  r.f32s(out.actuation.kd_nm_s_rad);
  r.f32s(out.actuation.tau_ff_nm);
  r.u32s(out.counters);
  return true;
}

bool decode_body(const std::uint8_t* body, std::size_t size, TelemetryFrame& out) noexcept {
  if (size != kTelemetryBodySize) return false;
  Reader r(body);
  out.tick = r.u32();
  r.f32s(out.telemetry.foot_phase);
  r.f32s(out.telemetry.desired_contact);
  out.telemetry.com_height_offset_m = r.f32();
  out.telemetry.friction_estimate = r.f32();
  out.telemetry.policy_steps = r.u32();
  r.u32s(out.stages);
  r.f32s(out.trace.action);
  out.trace.observation_crc = r.u32();
  out.trace.estimator_input_crc = r.u32();
  return true;
}

// ---- streaming decoder

FrameDecoder::Result FrameDecoder::complete(CobsStreamDecoder<kMaxPayloadSize>::Event ev) noexcept {
  using Ev = CobsStreamDecoder<kMaxPayloadSize>::Event;
  switch (ev) {
    case Ev::None:
    case Ev::Empty: return Result::None;
    case Ev::Truncated:
    case Ev::Overflow: ++counters_.framing_errors; return Result::FramingError;
    case Ev::Frame: break;
  }
  const std::uint8_t* p = cobs_.data();
  const std::size_t n = cobs_.size();
  if (n < kHeaderSize + kCrcSize) {
    ++counters_.framing_errors;
    return Result::FramingError;
  }
  const std::size_t covered = n - kCrcSize;
  const std::uint32_t crc_rx = static_cast<std::uint32_t>(p[covered]) |
                               (static_cast<std::uint32_t>(p[covered + 1]) << 8) |
                               (static_cast<std::uint32_t>(p[covered + 2]) << 16) |
                               (static_cast<std::uint32_t>(p[covered + 3]) << 24);
  if (crc32(p, covered) != crc_rx) {
    ++counters_.crc_errors;
    return Result::CrcError;
  }
  if (p[0] != kProtocolVersion) {
    ++counters_.version_errors;
    return Result::VersionError;
  }
  const auto type = static_cast<FrameType>(p[1]);
  const std::size_t expected = body_size(type);
  if (expected == 0 || expected != covered - kHeaderSize) {
    ++counters_.type_errors;
    return Result::TypeError;
  }
  const auto seq = static_cast<std::uint16_t>(p[2] | (p[3] << 8));
  track_sequence(seq);
  ++counters_.frames_ok;
  view_ = FrameView{type, seq, p + kHeaderSize, expected};
  return Result::Frame;
}

void FrameDecoder::track_sequence(std::uint16_t seq) noexcept {
  if (have_seq_) {
    const auto delta = static_cast<std::uint16_t>(seq - last_seq_);
    if (delta == 0 || delta >= 0x8000u) {  // duplicate or older: do not move the reference
      ++counters_.seq_stale;
      return;
    }
    counters_.seq_gaps += static_cast<std::uint32_t>(delta - 1u);
  }
  last_seq_ = seq;
  have_seq_ = true;
}

void FrameDecoder::reset() noexcept {
  cobs_.reset();
  counters_ = DecoderCounters{};
  have_seq_ = false;
  last_seq_ = 0;
}

// ---- names

const char* status_counter_name(StatusCounter c) noexcept {
  switch (c) {
    case StatusCounter::FramesOk: return "frames_ok";
    case StatusCounter::CrcErrors: return "crc_errors";
    case StatusCounter::FramingErrors: return "framing_errors";
    case StatusCounter::VersionErrors: return "version_errors";
    case StatusCounter::TypeErrors: return "type_errors";
    case StatusCounter::SeqGaps: return "seq_gaps";
    case StatusCounter::SeqStale: return "seq_stale";
    case StatusCounter::Periods: return "periods";
    case StatusCounter::Steps: return "steps";
    case StatusCounter::MissedPeriods: return "missed_periods";
    case StatusCounter::DampingEntries: return "damping_entries";
    case StatusCounter::Recoveries: return "recoveries";
    case StatusCounter::SensorNanRejects: return "sensor_nan_rejects";
    case StatusCounter::SensorRangeRejects: return "sensor_range_rejects";
    case StatusCounter::CommandClamps: return "command_clamps";
    case StatusCounter::CommandRejects: return "command_rejects";
    case StatusCounter::TorqueClamps: return "torque_clamps";
    case StatusCounter::PositionClamps: return "position_clamps";
    case StatusCounter::LateSensorFrames: return "late_sensor_frames";
    case StatusCounter::ControllerFaults: return "controller_faults";
    case StatusCounter::HoldPeriods: return "hold_periods";
    case StatusCounter::StanceEntries: return "stance_entries";
    case StatusCounter::StancePeriods: return "stance_periods";
    case StatusCounter::StanceRecoveries: return "stance_recoveries";
    case StatusCounter::DampingPeriods: return "damping_periods";
    case StatusCounter::FallDampingEntries: return "fall_damping_entries";
    case StatusCounter::SelfTestFailures: return "self_test_failures";
    case StatusCounter::kCount: break;
  }
  return "?";
}

const char* stage_name(Stage s) noexcept {
  switch (s) {
    case Stage::LinkRx: return "link_rx";
    case Stage::Safety: return "safety";
    case Stage::Observation: return "observation";
    case Stage::Estimator: return "estimator";
    case Stage::Policy: return "policy";
    case Stage::Pd: return "pd";
    case Stage::Controller: return "controller";
    case Stage::LinkTx: return "link_tx";
    case Stage::Total: return "total";
    case Stage::kCount: break;
  }
  return "?";
}

}  // namespace quadfx::link
