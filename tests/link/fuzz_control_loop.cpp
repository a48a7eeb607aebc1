// libFuzzer target for the board's control loop and safety supervisor (firmware/app).
//
// The input is a script. Each step takes an opcode byte and what it needs from the bytes that
// follow:
//   0-3  a Sensor frame for the next tick, CRC-valid, its floats from the input (any bit
//        pattern: NaN, infinities, out-of-range values) or, for opcodes 0-1, a plausible
//        state nudged by the input; then its Sync (one control period)
//   4    a Sync alone (a lost frame)
//   5    a Sensor frame delivered after its Sync (late)
//   6    raw bytes into the decoder (noise, truncated frames)
//   7    the next controller outputs come from the input (every bit pattern)
//   8    a Sensor frame with a flipped bit (corrupt), then its Sync
//   9    an outage of 1-64 periods
//   10   the controller-reset flag
//   11   a free-running period (run_period without lock-step)
// After every period the harness asserts the invariants (abort on a miss):
//   - Supervisor::check_actuation(limited_state(), actuation) holds: the PD torque bound over
//     the next period within each joint's torque limit, targets and gains within theirs;
//   - the mode is one of the five, the periods counter counts every period;
//   - a rejected (NaN or out of range) sensor frame is never what the actuation was limited on
//     (after Boot: before the first valid frame the state is the default frame at rest).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "quadfx/app/control_loop.hpp"
#include "quadfx/fw/robot.hpp"
#include "quadfx/link/protocol.hpp"

namespace ql = quadfx::link;
namespace fw = quadfx::fw;
namespace app = quadfx::app;

namespace {

struct Input {
  const std::uint8_t* p;
  std::size_t n;
  bool empty() const { return n == 0; }
  std::uint8_t byte() {
    if (n == 0) return 0;
    --n;
    return *p++;
  }
  float any_float() {
    std::uint32_t b = 0;
    for (int i = 0; i < 4; ++i) b |= static_cast<std::uint32_t>(byte()) << (8 * i);
    float f;
    std::memcpy(&f, &b, sizeof f);
    return f;
  }
  /// A value in [-1, 1] from one byte.
  float unit() { return (static_cast<float>(byte()) - 127.5f) / 127.5f; }
};

/// Outputs what the script says (every bit pattern), or a walking-like command.
class ScriptedController final : public fw::Controller {
 public:
  void reset() noexcept override { telemetry_ = fw::Telemetry{}; }
  void step(const fw::Sensors& s, const fw::Commands&, fw::Actuation& out) noexcept override {
    ++telemetry_.policy_steps;
    for (unsigned j = 0; j < 12; ++j) {
      out.q_des_rad[j] = s.q_rad[j] + 0.1f;
      out.qd_des_rad_s[j] = 0.0f;
      out.kp_nm_rad[j] = 40.0f;
      out.kd_nm_s_rad[j] = 1.5f;
      out.tau_ff_nm[j] = 0.0f;
    }
    if (have_script) {
      out = script;
      have_script = false;
    }
    for (unsigned l = 0; l < 4; ++l) telemetry_.desired_contact[l] = (telemetry_.policy_steps + l) % 2 ? 1.0f : 0.0f;
  }
  const fw::Telemetry& telemetry() const noexcept override { return telemetry_; }
  fw::Actuation script{};
  bool have_script = false;

 private:
  fw::Telemetry telemetry_{};
};

void fill(fw::JointVec& v, Input& in) {
  for (float& x : v) x = in.any_float();
}

[[noreturn]] void fail(const char* what) {
  (void)what;  // visible in the debugger / the crash report's stack
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Input in{data, size};
  ScriptedController ctrl;
  app::ControlLoop loop(ctrl, fw::kGo1, nullptr, nullptr);
  const app::Supervisor& sup = loop.supervisor();
  std::uint32_t tick = 0, periods = 0;
  std::uint16_t seq = 0;
  std::uint8_t w[ql::kMaxWireSize];
  fw::Sensors last_rejected{};
  bool rejected_last = false;

  auto check = [&](std::uint32_t expected_periods) {
    const app::LimitViolation v = sup.check_actuation(loop.limited_state(), loop.last_output().actuation);
    if (v) fail("actuation outside the limits");
    if (static_cast<std::uint8_t>(loop.mode()) > static_cast<std::uint8_t>(ql::SafetyMode::Stance)) fail("mode");
    if (loop.counter(ql::StatusCounter::Periods) != expected_periods) fail("periods counter");
    // (In Boot the state is the default frame at rest, which a frame can repeat byte for byte.)
    if (rejected_last && loop.mode() != ql::SafetyMode::Boot &&
        std::memcmp(&last_rejected, &loop.limited_state(), sizeof last_rejected) == 0 &&
        sup.check_sensors(last_rejected) != app::SensorCheck::Ok)
      fail("limited on a rejected frame");
  };
  auto sensor_frame = [&](std::uint8_t op, Input& src) {
    ql::SensorFrame f;
    f.tick = tick;
    if (op <= 1) {  // a plausible state, nudged
      f.sensors.q_rad = fw::kGo1.default_q_rad;
      for (unsigned j = 0; j < 12; ++j) {
        f.sensors.q_rad[j] += 1.2f * src.unit();
        f.sensors.qd_rad_s[j] = 60.0f * src.unit();
      }
      f.sensors.projected_gravity = {0.3f * src.unit(), 0.3f * src.unit(), -0.95f};
      f.sensors.omega_body_rad_s = {8.0f * src.unit(), 8.0f * src.unit(), src.unit()};
    } else {
      for (float& g : f.sensors.projected_gravity) g = src.any_float();
      for (float& o : f.sensors.omega_body_rad_s) o = src.any_float();
      fill(f.sensors.q_rad, src);
      fill(f.sensors.qd_rad_s, src);
    }
    f.commands.vx_mps = src.any_float();
    f.commands.freq_hz = src.any_float();
    f.gait_raw = src.byte();
    f.commands.gait = f.gait_raw < fw::kNumGaits ? static_cast<fw::Gait>(f.gait_raw) : fw::Gait::Trot;
    rejected_last = sup.check_sensors(f.sensors) != app::SensorCheck::Ok;
    last_rejected = f.sensors;
    return f;
  };
  auto sync = [&]() {
    loop.receive(w, ql::encode(ql::SyncFrame{tick, 0}, seq++, w, sizeof w));
    check(++periods);
  };

  while (!in.empty()) {
    const std::uint8_t op = static_cast<std::uint8_t>(in.byte() % 12);
    ++tick;
    switch (op) {
      case 0: case 1: case 2: case 3: {
        const ql::SensorFrame f = sensor_frame(op, in);
        loop.receive(w, ql::encode(f, seq++, w, sizeof w));
        sync();
        break;
      }
      case 4: sync(); break;
      case 5: {
        const ql::SensorFrame f = sensor_frame(0, in);
        sync();
        loop.receive(w, ql::encode(f, seq++, w, sizeof w));
        break;
      }
      case 6: {
        std::uint8_t raw[64];
        const std::size_t k = in.byte() % sizeof raw;
        for (std::size_t i = 0; i < k; ++i) raw[i] = in.byte();
        loop.receive(raw, k);
        periods = loop.counter(ql::StatusCounter::Periods);  // the noise may hold Sync frames
        check(periods);
        break;
      }
      case 7:
        fill(ctrl.script.q_des_rad, in);
        fill(ctrl.script.qd_des_rad_s, in);
        fill(ctrl.script.kp_nm_rad, in);
        fill(ctrl.script.kd_nm_s_rad, in);
        fill(ctrl.script.tau_ff_nm, in);
        ctrl.have_script = true;
        break;
      case 8: {
        const ql::SensorFrame f = sensor_frame(0, in);
        const std::size_t n = ql::encode(f, seq++, w, sizeof w);
        w[1 + in.byte() % (n - 2)] ^= static_cast<std::uint8_t>(1u << (in.byte() % 8));
        loop.receive(w, n);
        rejected_last = false;
        sync();
        break;
      }
      case 9: {
        const int k = 1 + in.byte() % 64;  // longer outages come from repeating the opcode
        for (int i = 0; i < k; ++i, ++tick) sync();
        break;
      }
      case 10: {
        ql::SensorFrame f = sensor_frame(0, in);
        f.flags = ql::kSensorFlagResetController;
        loop.receive(w, ql::encode(f, seq++, w, sizeof w));
        sync();
        break;
      }
      case 11: {
        const ql::SensorFrame f = sensor_frame(1, in);
        loop.receive(w, ql::encode(f, seq++, w, sizeof w));
        loop.run_period(tick, false);
        check(++periods);
        break;
      }
    }
  }
  return 0;
}
