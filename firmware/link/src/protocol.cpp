#include "quadfx/link/protocol.hpp"

#include <cstring>

#include "quadfx/link/crc32.hpp"
#include "quadfx/link/words.hpp"

namespace quadfx::link {

namespace {

// ---- the frame layouts, declared once
//
// Each frame type's body is the list of its fields in wire order, in Layout<Frame>::fields.
// encode() walks that list with a Writer, decode_body() with a Reader, and a Sizer checks at
// compile time that it adds up to the body size protocol.hpp states. A field is one of
//   v.u8(x)  v.u16(x)  v.u32(x)  v.f32(x)   one little-endian value
//   v.f32s(a)  v.u32s(a)                    a std::array, element by element
//   v.enum_u8(e, last, fallback)            an enum as one byte; decoding a byte above `last`
//                                           gives `fallback`
//   v.enum_u8(e, last, fallback, raw)       the same, and decoding keeps the received byte in raw
// `F` is the frame type, const when encoding.
template <typename Frame>
struct Layout;

template <>
struct Layout<SensorFrame> {
  static constexpr FrameType kType = FrameType::Sensor;
  static constexpr std::size_t kBodySize = kSensorBodySize;
  template <typename V, typename F>
  static constexpr void fields(V& v, F& f) noexcept {
    v.u32(f.tick);
    v.u8(f.flags);
    v.f32s(f.sensors.projected_gravity);
    v.f32s(f.sensors.omega_body_rad_s);
    v.f32s(f.sensors.q_rad);
    v.f32s(f.sensors.qd_rad_s);
    v.f32(f.commands.vx_mps);
    v.f32(f.commands.vy_mps);
    v.f32(f.commands.wz_rad_s);
    v.enum_u8(f.commands.gait, fw::Gait::Bound, fw::Gait::Trot, f.gait_raw);
    v.f32(f.commands.freq_hz);
    v.f32(f.commands.duty);
    v.f32(f.commands.com_height_offset_m);
    v.f32(f.commands.swing_height_m);
    v.f32(f.commands.pitch_rad);
  }
};

template <>
struct Layout<SyncFrame> {
  static constexpr FrameType kType = FrameType::Sync;
  static constexpr std::size_t kBodySize = kSyncBodySize;
  template <typename V, typename F>
  static constexpr void fields(V& v, F& f) noexcept {
    v.u32(f.tick);
    v.u8(f.flags);
  }
};

template <>
struct Layout<ActuationFrame> {
  static constexpr FrameType kType = FrameType::Actuation;
  static constexpr std::size_t kBodySize = kActuationBodySize;
  template <typename V, typename F>
  static constexpr void fields(V& v, F& f) noexcept {
    v.u32(f.tick);
    v.u16(f.sensor_seq);
    v.enum_u8(f.mode, app::kLastSafetyMode, SafetyMode::Damping);
    v.u8(f.flags);
    v.f32s(f.actuation.q_des_rad);
    v.f32s(f.actuation.qd_des_rad_s);
    v.f32s(f.actuation.kp_nm_rad);
    v.f32s(f.actuation.kd_nm_s_rad);
    v.f32s(f.actuation.tau_ff_nm);
    v.u32s(f.counters);
  }
};

template <>
struct Layout<TelemetryFrame> {
  static constexpr FrameType kType = FrameType::Telemetry;
  static constexpr std::size_t kBodySize = kTelemetryBodySize;
  template <typename V, typename F>
  static constexpr void fields(V& v, F& f) noexcept {
    v.u32(f.tick);
    v.f32s(f.telemetry.foot_phase);
    v.f32s(f.telemetry.desired_contact);
    v.f32(f.telemetry.com_height_offset_m);
    v.f32(f.telemetry.friction_estimate);
    v.u32(f.telemetry.policy_steps);
    v.u32s(f.stages);
    v.f32s(f.trace.action);
    v.u32(f.trace.observation_crc);
    v.u32(f.trace.estimator_input_crc);
  }
};

// ---- the three walks of a layout: size, write, read

class Sizer {
 public:
  template <typename T>
  constexpr void u8(const T&) noexcept { bytes_ += 1; }
  template <typename T>
  constexpr void u16(const T&) noexcept { bytes_ += 2; }
  template <typename T>
  constexpr void u32(const T&) noexcept { bytes_ += 4; }
  template <typename T>
  constexpr void f32(const T&) noexcept { bytes_ += 4; }
  template <typename T, std::size_t N>
  constexpr void f32s(const std::array<T, N>&) noexcept { bytes_ += 4 * N; }
  template <typename T, std::size_t N>
  constexpr void u32s(const std::array<T, N>&) noexcept { bytes_ += 4 * N; }
  template <typename E>
  constexpr void enum_u8(const E&, E, E) noexcept { bytes_ += 1; }
  template <typename E>
  constexpr void enum_u8(const E&, E, E, const std::uint8_t&) noexcept { bytes_ += 1; }
  constexpr std::size_t bytes() const noexcept { return bytes_; }

 private:
  std::size_t bytes_ = 0;
};

template <typename Frame>
constexpr std::size_t layout_bytes() noexcept {
  Sizer s;
  const Frame f{};
  Layout<Frame>::fields(s, f);
  return s.bytes();
}
static_assert(layout_bytes<SensorFrame>() == kSensorBodySize, "Sensor layout and kSensorBodySize differ");
static_assert(layout_bytes<SyncFrame>() == kSyncBodySize, "Sync layout and kSyncBodySize differ");
static_assert(layout_bytes<ActuationFrame>() == kActuationBodySize, "Actuation layout and kActuationBodySize differ");
static_assert(layout_bytes<TelemetryFrame>() == kTelemetryBodySize, "Telemetry layout and kTelemetryBodySize differ");

// Little-endian writer over a buffer the caller sized (a moving pointer, post-increment
// stores; f32 arrays word by word). On little-endian targets a u32 / f32 is one unaligned
// store (ARMv7-M and x86 allow them), elsewhere byte by byte.
class Writer {
 public:
  explicit Writer(std::uint8_t* buf) noexcept : begin_(buf), p_(buf) {}
  void u8(std::uint8_t v) noexcept { *p_++ = v; }
  void u16(std::uint16_t v) noexcept {
    u8(static_cast<std::uint8_t>(v & 0xFFu));
    u8(static_cast<std::uint8_t>(v >> 8));
  }
  void u32(std::uint32_t v) noexcept {
    detail::store_le32(p_, v);
    p_ += 4;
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
    // Unrolled: otherwise GCC turns the status counters' loop into a call of the library's
    // memcpy, 60 instructions more per actuation frame on the M4 (target.profile_stages).
#pragma GCC unroll 32
    for (std::uint32_t x : v) u32(x);
  }
  template <typename E>
  void enum_u8(E v, E /*last*/, E /*fallback*/) noexcept {
    u8(static_cast<std::uint8_t>(v));
  }
  template <typename E>
  void enum_u8(E v, E /*last*/, E /*fallback*/, std::uint8_t /*raw: the value is sent*/) noexcept {
    u8(static_cast<std::uint8_t>(v));
  }
  std::size_t size() const noexcept { return static_cast<std::size_t>(p_ - begin_); }

 private:
  std::uint8_t* begin_;
  std::uint8_t* p_;
};

// Little-endian reader over a body whose length decode_body() checked. Values are returned
// from one load each (next_u32 / next_f32): assigning them keeps the array loops free of the
// source / destination overlap checks GCC adds when a helper writes through a reference.
class Reader {
 public:
  explicit Reader(const std::uint8_t* buf) noexcept : p_(buf) {}
  void u8(std::uint8_t& v) noexcept { v = *p_++; }
  void u16(std::uint16_t& v) noexcept {
    v = static_cast<std::uint16_t>(p_[0] | (p_[1] << 8));
    p_ += 2;
  }
  void u32(std::uint32_t& v) noexcept { v = next_u32(); }
  void f32(float& v) noexcept { v = next_f32(); }
  template <std::size_t N>
  void f32s(std::array<float, N>& v) noexcept {
    for (float& x : v) x = next_f32();
  }
  template <std::size_t N>
  void u32s(std::array<std::uint32_t, N>& v) noexcept {
    for (std::uint32_t& x : v) x = next_u32();
  }
  template <typename E>
  void enum_u8(E& v, E last, E fallback) noexcept {
    std::uint8_t raw = 0;
    enum_u8(v, last, fallback, raw);
  }
  template <typename E>
  void enum_u8(E& v, E last, E fallback, std::uint8_t& raw) noexcept {
    u8(raw);
    v = raw <= static_cast<std::uint8_t>(last) ? static_cast<E>(raw) : fallback;
  }

 private:
  std::uint32_t next_u32() noexcept {
    const std::uint32_t v = detail::load_le32(p_);
    p_ += 4;
    return v;
  }
  float next_f32() noexcept {
    const std::uint32_t bits = next_u32();
    float v = 0.0f;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  const std::uint8_t* p_;
};

// Header + body (+ CRC) into a payload scratch, then COBS with both delimiters into `out`.
template <typename Frame>
std::size_t encode_frame(const Frame& f, std::uint16_t seq, std::uint8_t* out, std::size_t capacity) noexcept {
  alignas(4) std::uint8_t payload[kMaxPayloadSize];  // aligned: the CRC reads it in words
  Writer w(payload);
  w.u8(kProtocolVersion);
  w.u8(static_cast<std::uint8_t>(Layout<Frame>::kType));
  w.u16(seq);
  Layout<Frame>::fields(w, f);
  // The layout's size is checked at compile time (layout_bytes): a constant length lets the
  // compiler specialise the CRC and COBS loops, as it cannot prove w.size() constant.
  constexpr std::size_t covered = kHeaderSize + Layout<Frame>::kBodySize;
  w.u32(crc32(payload, covered));
  constexpr std::size_t payload_len = covered + kCrcSize;
  if (capacity < cobs_max_encoded_size(payload_len) + 2) return 0;
  out[0] = 0x00u;
  const std::size_t n = cobs_encode(payload, payload_len, out + 1, capacity - 2);
  if (n == 0) return 0;
  out[n + 1] = 0x00u;
  return n + 2;
}

template <typename Frame>
bool decode_frame(const std::uint8_t* body, std::size_t size, Frame& out) noexcept {
  if (size != Layout<Frame>::kBodySize) return false;
  Reader r(body);
  Layout<Frame>::fields(r, out);
  return true;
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

std::size_t encode(const SensorFrame& f, std::uint16_t seq, std::uint8_t* out, std::size_t capacity) noexcept {
  return encode_frame(f, seq, out, capacity);
}
std::size_t encode(const SyncFrame& f, std::uint16_t seq, std::uint8_t* out, std::size_t capacity) noexcept {
  return encode_frame(f, seq, out, capacity);
}
std::size_t encode(const ActuationFrame& f, std::uint16_t seq, std::uint8_t* out, std::size_t capacity) noexcept {
  return encode_frame(f, seq, out, capacity);
}
std::size_t encode(const TelemetryFrame& f, std::uint16_t seq, std::uint8_t* out, std::size_t capacity) noexcept {
  return encode_frame(f, seq, out, capacity);
}

bool decode_body(const std::uint8_t* body, std::size_t size, SensorFrame& out) noexcept {
  return decode_frame(body, size, out);
}
bool decode_body(const std::uint8_t* body, std::size_t size, SyncFrame& out) noexcept {
  return decode_frame(body, size, out);
}
bool decode_body(const std::uint8_t* body, std::size_t size, ActuationFrame& out) noexcept {
  return decode_frame(body, size, out);
}
bool decode_body(const std::uint8_t* body, std::size_t size, TelemetryFrame& out) noexcept {
  return decode_frame(body, size, out);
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
