// On-board test of the link and the control loop (QEMU, label target): the golden frames
// encode to the same bytes as on the host, decoding and every-bit-flip rejection work on the
// target, and the loop's watchdog / damping / recovery behave as in the host unit tests.
#include <cmath>
#include <cstdint>
#include <limits>

#include "harness.hpp"
#include "link_golden.hpp"
#include "quadfx/app/control_loop.hpp"
#include "quadfx/fw/reference_controller.hpp"
#include "quadfx/link/crc32.hpp"
#include "quadfx/link/protocol.hpp"

namespace ql = quadfx::link;
namespace fw = quadfx::fw;
namespace app = quadfx::app;

namespace {

std::uint8_t g_tx[16384];
std::size_t g_tx_size = 0;
void tx(void*, const std::uint8_t* d, std::size_t n) {
  for (std::size_t i = 0; i < n && g_tx_size < sizeof g_tx; ++i) g_tx[g_tx_size++] = d[i];
}

fw::ReferenceController g_controller;
app::ControlLoop g_loop(g_controller, fw::kGo1, &tx, nullptr);
std::uint16_t g_seq = 0;

void period(std::uint32_t tick, const fw::Sensors* s) {
  std::uint8_t w[ql::kMaxWireSize];
  if (s) {
    ql::SensorFrame f = ql::golden::sensor_frame();
    f.tick = tick;
    f.sensors = *s;
    g_loop.receive(w, ql::encode(f, g_seq++, w, sizeof w));
  }
  g_loop.receive(w, ql::encode(ql::SyncFrame{tick, 0}, g_seq++, w, sizeof w));
}

}  // namespace

QFX_TEST(crc32_check_value) {
  const std::uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  QFX_CHECK_EQ(ql::crc32(check, sizeof check), 0xCBF43926u);
}

QFX_TEST(golden_frames_encode_to_host_bytes) {
  std::uint8_t w[ql::kMaxWireSize];
  std::size_t n = ql::encode(ql::golden::sensor_frame(), ql::golden::kSensorSeq, w, sizeof w);
  QFX_CHECK_EQ(n, ql::golden::kSensorWireSize);
  QFX_CHECK_EQ(ql::crc32(w, n), ql::golden::kSensorWireCrc);
  n = ql::encode(ql::golden::actuation_frame(), ql::golden::kActuationSeq, w, sizeof w);
  QFX_CHECK_EQ(n, ql::golden::kActuationWireSize);
  QFX_CHECK_EQ(ql::crc32(w, n), ql::golden::kActuationWireCrc);
}

QFX_TEST(decode_round_trip_and_every_bit_flip_rejected) {
  std::uint8_t w[ql::kMaxWireSize];
  const ql::SensorFrame f = ql::golden::sensor_frame();
  const std::size_t n = ql::encode(f, 7, w, sizeof w);
  ql::FrameDecoder dec;
  int frames = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (dec.push(w[i]) == ql::FrameDecoder::Result::Frame) {
      ++frames;
      ql::SensorFrame g;
      QFX_CHECK(ql::decode_body(dec.frame().body, dec.frame().body_size, g));
      QFX_CHECK(g.tick == f.tick && g.sensors.q_rad == f.sensors.q_rad && g.commands.vx_mps == f.commands.vx_mps);
    }
  }
  QFX_CHECK_EQ(frames, 1);
  int accepted = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      ql::FrameDecoder d;
      w[i] = static_cast<std::uint8_t>(w[i] ^ (1u << bit));
      for (std::size_t k = 0; k < n; ++k)
        if (d.push(w[k]) == ql::FrameDecoder::Result::Frame) ++accepted;
      w[i] = static_cast<std::uint8_t>(w[i] ^ (1u << bit));
    }
  }
  QFX_CHECK_EQ(accepted, 0);
}

QFX_TEST(loop_watchdog_damping_and_recovery) {
  fw::Sensors s;
  s.q_rad = fw::kGo1.default_q_rad;
  std::uint32_t tick = 0;
  for (int i = 0; i < 4; ++i) period(++tick, &s);
  QFX_CHECK(g_loop.mode() == ql::SafetyMode::Run);
  period(++tick, nullptr);
  QFX_CHECK(g_loop.mode() == ql::SafetyMode::Hold);
  period(++tick, nullptr);
  QFX_CHECK(g_loop.mode() == ql::SafetyMode::Damping);
  fw::Sensors bad = s;
  bad.qd_rad_s[4] = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < 5; ++i) period(++tick, &bad);
  QFX_CHECK(g_loop.mode() == ql::SafetyMode::Damping);
  for (int i = 0; i < 2; ++i) period(++tick, &s);
  QFX_CHECK(g_loop.mode() == ql::SafetyMode::Run);
  QFX_CHECK_EQ(g_loop.counter(ql::StatusCounter::DampingEntries), 1);
  QFX_CHECK_EQ(g_loop.counter(ql::StatusCounter::Recoveries), 1);
  QFX_CHECK_EQ(g_loop.counter(ql::StatusCounter::SensorNanRejects), 5);
  QFX_CHECK_EQ(g_loop.counter(ql::StatusCounter::Periods), tick);
  // Every period answered with an actuation and a telemetry frame.
  ql::FrameDecoder d;
  int act = 0, tel = 0;
  for (std::size_t i = 0; i < g_tx_size; ++i) {
    if (d.push(g_tx[i]) != ql::FrameDecoder::Result::Frame) continue;
    if (d.frame().type == ql::FrameType::Actuation) ++act;
    if (d.frame().type == ql::FrameType::Telemetry) ++tel;
  }
  QFX_CHECK_EQ(act, static_cast<int>(tick));
  QFX_CHECK_EQ(tel, static_cast<int>(tick));
}

int main() { return qfx_test::run_all("link"); }
