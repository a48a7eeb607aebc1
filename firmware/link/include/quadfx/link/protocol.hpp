// The quadfx serial link: one definition shared by the board firmware and the host bridge.
//
// Wire format of one frame (every frame, both directions):
//
//   0x00 | COBS( payload ) | 0x00
//
//   payload = header | body | crc
//     header  u8  protocol version (kProtocolVersion)
//             u8  frame type (FrameType)
//             u16 sequence number, per sender, +1 for every frame sent (any type), wraps
//     body    fixed layout per type, below; its length is part of the type's contract
//     crc     u32 CRC-32 (crc32.hpp) of header and body
//
// Every multi-byte field is little-endian; f32 is the IEEE-754 binary32 bit pattern (NaN and
// infinities travel unchanged, so the receiver can reject them). Each type's fields are
// declared once, in wire order, in the layout tables of protocol.cpp (Layout<Frame>); encode
// and decode both walk that table field by field (no struct memcpy, so padding and host
// endianness never reach the wire), and the body sizes below are checked against it when it
// compiles.
// The leading 0x00 ends any garbage in front of the frame, so a receiver resynchronises on
// the very next frame after noise; empty frames between two delimiters are ignored.
//
// Frame types and bodies (offsets in bytes from the start of the body):
//
//   Sensor     host -> board, 158 bytes: what the robot's sensors and the operator say.
//     0 u32 tick (control period index)      4 u8 flags (SensorFlags)
//     5 f32[3] projected_gravity            17 f32[3] omega_body_rad_s
//    29 f32[12] q_rad                       77 f32[12] qd_rad_s
//   125 f32 vx_mps   129 f32 vy_mps   133 f32 wz_rad_s   137 u8 gait
//   138 f32 freq_hz  142 f32 duty     146 f32 com_height_offset_m
//   150 f32 swing_height_m            154 f32 pitch_rad
//
//   Sync       host -> board, 5 bytes: a control period boundary (the board's timer
//     0 u32 tick   interrupt, sent by the simulator in lock-step host-in-the-loop).
//     4 u8 flags (SyncFlags): with kSyncFlagStop no period runs; the board reports and stops.
//
//   Actuation  board -> host, 248 + 4 * kNumStatusCounters bytes: the joint commands of one
//     control period and the supervisor's status.
//     0 u32 tick (period it answers)   4 u16 sensor_seq (sequence of the sensor frame used)
//     6 u8 mode (SafetyMode)           7 u8 flags (ActuationFlags)
//     8 f32[12] q_des_rad   56 f32[12] qd_des_rad_s   104 f32[12] kp_nm_rad
//   152 f32[12] kd_nm_s_rad   200 f32[12] tau_ff_nm
//   248 u32[kNumStatusCounters] counters, in StatusCounter order
//
//   Telemetry  board -> host, 104 + 4 * kNumStages bytes: what the controller decided, the
//     per-stage counts of the period, and a trace of the networks (to compare board and host
//     bit for bit: the policy output and CRC-32s of the network input vectors).
//     0 u32 tick   4 f32[4] foot_phase   20 f32[4] desired_contact
//    36 f32 com_height_offset_m   40 f32 friction_estimate   44 u32 policy_steps
//    48 u32[kNumStages] stage counts (Stage order), in the board's counter units
//    48 + 4 * kNumStages: f32[12] policy action (last network output, as the controller
//       uses it), u32 CRC-32 of the policy observation floats, u32 CRC-32 of the estimator
//       input floats (0 when the controller has no such network)
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "quadfx/app/safety_mode.hpp"
#include "quadfx/fw/types.hpp"
#include "quadfx/link/cobs.hpp"

namespace quadfx::link {

inline constexpr std::uint8_t kProtocolVersion = 1;

enum class FrameType : std::uint8_t { Sensor = 1, Sync = 2, Actuation = 3, Telemetry = 4 };

/// Sensor frame flags.
enum SensorFlags : std::uint8_t {
  kSensorFlagResetController = 1u << 0,  // reset the controller before this period
};

/// Sync frame flags.
enum SyncFlags : std::uint8_t {
  kSyncFlagStop = 1u << 0,  // end of the session: no period; the board prints its report, exits
};

/// The failsafe rung the board is in, carried in the actuation frame: the ladder's state
/// (quadfx/app/safety_mode.hpp, app::FailsafeLadder), one byte on the wire.
using SafetyMode = app::SafetyMode;
using app::safety_mode_name;

enum ActuationFlags : std::uint8_t {
  kActuationFlagFresh = 1u << 0,        // a valid sensor frame was used this period
  kActuationFlagPolicyTick = 1u << 1,   // the networks ran this period
};

/// Every event the board counts, reported in every actuation frame (wrapping u32 counters).
enum class StatusCounter : std::uint8_t {
  FramesOk = 0,        // frames that passed every check (any type)
  CrcErrors,           // CRC mismatch
  FramingErrors,       // COBS truncated, overlong, or shorter than a header + CRC
  VersionErrors,       // wrong protocol version
  TypeErrors,          // unknown type, wrong body length, or a type the board never receives
  SeqGaps,             // frames missed according to the sequence numbers
  SeqStale,            // frames older than one already received (late or duplicated)
  Periods,             // control periods run
  Steps,               // controller steps (fresh valid frames, and hold periods)
  MissedPeriods,       // periods without a fresh valid sensor frame
  DampingEntries,      // transitions into damping mode
  Recoveries,          // transitions from damping back to run
  SensorNanRejects,    // sensor frames rejected for a NaN or infinity
  SensorRangeRejects,  // sensor frames rejected for a value out of range
  CommandClamps,       // command fields clamped to the robot's ranges
  CommandRejects,      // command fields replaced (unknown gait, NaN command)
  TorqueClamps,        // joint commands limited to the torque limit
  PositionClamps,      // joint targets limited to the joint range
  LateSensorFrames,    // valid sensor frames superseded before use, or for an old tick
  ControllerFaults,    // controller outputs with a NaN/infinity (replaced by damping)
  HoldPeriods,         // periods in hold (the first rung of the failsafe ladder)
  StanceEntries,       // transitions into stance (second rung)
  StancePeriods,       // periods in stance
  StanceRecoveries,    // transitions from stance back to run
  DampingPeriods,      // periods in damping (last rung; boot not included)
  FallDampingEntries,  // damping entries straight from hold/stance because the body was falling
  SelfTestFailures,    // boot self-test: golden network steps that did not match (Run refused)
  kCount
};
inline constexpr std::size_t kNumStatusCounters = static_cast<std::size_t>(StatusCounter::kCount);
using StatusCounters = std::array<std::uint32_t, kNumStatusCounters>;

/// Short, stable names of the counters (for logs and summaries).
const char* status_counter_name(StatusCounter c) noexcept;

/// Stages of one control period whose cost the board measures.
enum class Stage : std::uint8_t {
  LinkRx = 0,   // byte reception and frame decoding (since the previous period)
  Safety,       // sensor checks, command and actuation clamps, watchdog
  Observation,  // observation build (reported by the controller, 0 when not split)
  Estimator,    // LSTM estimator step (reported by the controller)
  Policy,       // policy MLP (reported by the controller)
  Pd,           // PD / execution after the policy (reported by the controller)
  Controller,   // the whole controller.step()
  LinkTx,       // encoding and sending the reply frames (previous period)
  Total,        // the whole period, rx excluded
  kCount
};
inline constexpr std::size_t kNumStages = static_cast<std::size_t>(Stage::kCount);
using StageCounts = std::array<std::uint32_t, kNumStages>;
const char* stage_name(Stage s) noexcept;

struct SensorFrame {
  std::uint32_t tick = 0;
  std::uint8_t flags = 0;
  fw::Sensors sensors{};
  fw::Commands commands{};
  /// Raw gait byte as received; decode keeps it even when it names no known gait, so the
  /// supervisor can reject it (commands.gait is then Trot).
  std::uint8_t gait_raw = static_cast<std::uint8_t>(fw::Gait::Trot);
};

struct SyncFrame {
  std::uint32_t tick = 0;
  std::uint8_t flags = 0;
};

struct ActuationFrame {
  std::uint32_t tick = 0;
  std::uint16_t sensor_seq = 0;
  SafetyMode mode = SafetyMode::Boot;
  std::uint8_t flags = 0;
  fw::Actuation actuation{};
  StatusCounters counters{};
};

/// What the networks saw and produced in the last policy step (NetworkTrace in telemetry).
struct NetworkTrace {
  fw::JointVec action{};
  std::uint32_t observation_crc = 0;
  std::uint32_t estimator_input_crc = 0;
};

struct TelemetryFrame {
  std::uint32_t tick = 0;
  fw::Telemetry telemetry{};
  StageCounts stages{};
  NetworkTrace trace{};
};

inline constexpr std::size_t kHeaderSize = 4;
inline constexpr std::size_t kCrcSize = 4;
inline constexpr std::size_t kSensorBodySize = 158;
inline constexpr std::size_t kSyncBodySize = 5;
inline constexpr std::size_t kActuationBodySize = 248 + 4 * kNumStatusCounters;
inline constexpr std::size_t kTelemetryBodySize = 104 + 4 * kNumStages;
inline constexpr std::size_t kMaxBodySize = kActuationBodySize;
inline constexpr std::size_t kMaxPayloadSize = kHeaderSize + kMaxBodySize + kCrcSize;
/// Largest frame on the wire, both delimiters included.
inline constexpr std::size_t kMaxWireSize = cobs_max_encoded_size(kMaxPayloadSize) + 2;

/// Body length of a type, 0 for an unknown type.
std::size_t body_size(FrameType type) noexcept;

// ---- encoding: payload -> wire bytes. Each returns the wire length, 0 if `capacity` is
// smaller than needed (kMaxWireSize always suffices).
std::size_t encode(const SensorFrame& f, std::uint16_t seq, std::uint8_t* out, std::size_t capacity) noexcept;
std::size_t encode(const SyncFrame& f, std::uint16_t seq, std::uint8_t* out, std::size_t capacity) noexcept;
std::size_t encode(const ActuationFrame& f, std::uint16_t seq, std::uint8_t* out, std::size_t capacity) noexcept;
std::size_t encode(const TelemetryFrame& f, std::uint16_t seq, std::uint8_t* out, std::size_t capacity) noexcept;

// ---- body decoding (the frame was already checked by FrameDecoder). Return false when the
// length does not match the type.
bool decode_body(const std::uint8_t* body, std::size_t size, SensorFrame& out) noexcept;
bool decode_body(const std::uint8_t* body, std::size_t size, SyncFrame& out) noexcept;
bool decode_body(const std::uint8_t* body, std::size_t size, ActuationFrame& out) noexcept;
bool decode_body(const std::uint8_t* body, std::size_t size, TelemetryFrame& out) noexcept;

/// A frame that passed framing, CRC, version, type and length checks.
struct FrameView {
  FrameType type;
  std::uint16_t seq;
  const std::uint8_t* body;
  std::size_t body_size;
};

/// Link-level counters of one receiver.
struct DecoderCounters {
  std::uint32_t frames_ok = 0;
  std::uint32_t crc_errors = 0;
  std::uint32_t framing_errors = 0;
  std::uint32_t version_errors = 0;
  std::uint32_t type_errors = 0;
  std::uint32_t seq_gaps = 0;   // frames missing between consecutive sequence numbers
  std::uint32_t seq_stale = 0;  // frames whose sequence is not newer than the last one
};

/// Streaming receiver: framing, CRC, version, type/length and sequence tracking. Feed it every
/// received byte; it never blocks, never allocates, and resynchronises at the next delimiter
/// after any garbage.
class FrameDecoder {
 public:
  enum class Result : std::uint8_t {
    None,           // nothing complete yet
    Frame,          // frame() holds a valid frame
    CrcError,
    FramingError,
    VersionError,
    TypeError,
  };

  Result push(std::uint8_t byte) noexcept {
    const auto ev = cobs_.push(byte);  // inlined: most bytes end here
    if (ev == CobsStreamDecoder<kMaxPayloadSize>::Event::None) return Result::None;
    return complete(ev);
  }
  /// Consumes bytes up to the end of the first frame (valid or not) or all of them; returns the
  /// count consumed and, in `result`, what the last consumed byte completed (None: nothing).
  std::size_t feed(const std::uint8_t* data, std::size_t n, Result& result) noexcept {
    CobsStreamDecoder<kMaxPayloadSize>::Event ev;
    const std::size_t used = cobs_.feed(data, n, ev);
    result = ev == CobsStreamDecoder<kMaxPayloadSize>::Event::None ? Result::None : complete(ev);
    return used;
  }
  /// Valid after push() or feed() returned Frame, until the next push / feed.
  const FrameView& frame() const noexcept { return view_; }
  const DecoderCounters& counters() const noexcept { return counters_; }
  void reset() noexcept;

 private:
  Result complete(CobsStreamDecoder<kMaxPayloadSize>::Event ev) noexcept;
  void track_sequence(std::uint16_t seq) noexcept;

  CobsStreamDecoder<kMaxPayloadSize> cobs_{};
  FrameView view_{FrameType::Sensor, 0, nullptr, 0};
  DecoderCounters counters_{};
  std::uint16_t last_seq_ = 0;
  bool have_seq_ = false;
};

}  // namespace quadfx::link
