// libFuzzer target for the link's streaming decoder (the code that parses untrusted bytes).
//
// Properties checked on every input, besides "no crash, no sanitizer report":
//  - every accepted frame has the body length of its type and decodes with decode_body;
//  - re-encoding a decoded frame with the same sequence number gives a frame that a fresh
//    decoder accepts with the same body bytes (the layouts are bijective);
//  - the counters add up: every delimiter-terminated non-empty frame is either accepted or
//    counted as exactly one error.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "quadfx/link/protocol.hpp"

namespace ql = quadfx::link;

namespace {

template <typename Frame>
void check_round_trip(const ql::FrameView& v) {
  Frame f;
  if (!ql::decode_body(v.body, v.body_size, f)) std::abort();
  std::uint8_t wire[ql::kMaxWireSize];
  const std::size_t n = ql::encode(f, v.seq, wire, sizeof wire);
  if (n == 0) std::abort();
  ql::FrameDecoder again;
  bool seen = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (again.push(wire[i]) == ql::FrameDecoder::Result::Frame) {
      const ql::FrameView& w = again.frame();
      if (seen || w.type != v.type || w.seq != v.seq || w.body_size != v.body_size) std::abort();
      // Sensor frames normalise an unknown gait byte only in commands.gait; the raw byte is
      // re-encoded from commands.gait, so skip the body comparison in that one case.
      const bool gait_normalised =
          v.type == ql::FrameType::Sensor && v.body[137] >= quadfx::fw::kNumGaits;
      // SafetyMode is normalised the same way for out-of-range mode bytes.
      const bool mode_normalised =
          v.type == ql::FrameType::Actuation && v.body[6] > static_cast<std::uint8_t>(ql::SafetyMode::Stance);
      if (!gait_normalised && !mode_normalised &&
          std::memcmp(w.body, v.body, v.body_size) != 0)
        std::abort();
      seen = true;
    }
  }
  if (!seen) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ql::FrameDecoder dec;
  std::uint32_t accepted = 0, errors = 0;
  for (std::size_t i = 0; i < size; ++i) {
    const auto r = dec.push(data[i]);
    if (r == ql::FrameDecoder::Result::None) continue;
    if (r != ql::FrameDecoder::Result::Frame) {
      ++errors;
      continue;
    }
    ++accepted;
    const ql::FrameView v = dec.frame();
    if (v.body_size != ql::body_size(v.type)) std::abort();
    switch (v.type) {
      case ql::FrameType::Sensor: check_round_trip<ql::SensorFrame>(v); break;
      case ql::FrameType::Sync: check_round_trip<ql::SyncFrame>(v); break;
      case ql::FrameType::Actuation: check_round_trip<ql::ActuationFrame>(v); break;
      case ql::FrameType::Telemetry: check_round_trip<ql::TelemetryFrame>(v); break;
      default: std::abort();
    }
  }
  const ql::DecoderCounters& c = dec.counters();
  if (c.frames_ok != accepted) std::abort();
  // The bulk path (feed) gives exactly the same results and counters as push().
  ql::FrameDecoder bulk;
  std::uint32_t bulk_ok = 0, bulk_err = 0;
  for (std::size_t i = 0; i < size;) {
    ql::FrameDecoder::Result r;
    const std::size_t used = bulk.feed(data + i, size - i, r);
    if (used == 0) std::abort();
    i += used;
    if (r == ql::FrameDecoder::Result::Frame) ++bulk_ok;
    else if (r != ql::FrameDecoder::Result::None) ++bulk_err;
  }
  const ql::DecoderCounters& b = bulk.counters();
  if (bulk_ok != accepted || bulk_err != errors || b.frames_ok != c.frames_ok || b.crc_errors != c.crc_errors ||
      b.framing_errors != c.framing_errors || b.seq_gaps != c.seq_gaps || b.seq_stale != c.seq_stale)
    std::abort();
  if (c.crc_errors + c.framing_errors + c.version_errors + c.type_errors != errors) std::abort();
  return 0;
}
