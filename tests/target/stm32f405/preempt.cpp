// The frame hand-over under preemption at random points (stm32f405, QEMU netduinoplus2): no
// period ever uses a torn frame, whichever context preempts the other.
//
// Every sensor frame k carries one key (k mod 1024) in every field a period uses (12 joint
// angles, 12 joint rates, a body rate, two commands); the controller checks, at each step,
// that all fields carry the same key. An interrupt fires at random intervals of the
// emulator's 1 ns-per-instruction clock, so anywhere inside a period or a frame's decoding
// (SysTick: QEMU 7.2's TIM2-5 update interrupt is unusable, quadfx/drivers/stm32f4.hpp)
// (the intervals are chosen per phase, a little longer than the interrupt's own work):
//   A. the period in the thread (run_period(tick, false) in a loop), the UART path in the
//      interrupt (a frame encoded and fed to receive_async): a period is preempted when the
//      interrupt ran during it;
//   B. the UART path in the thread (frames fed byte chunk by chunk), the period in the
//      interrupt: a period preempts when it starts while the thread is inside receive_async.
// Each phase runs until kPreemptedPerPhase preempted periods; both must find 0 torn frames.
// The control: the same phase B with the frame copied through a plain shared struct instead
// of the loop's mailbox finds torn frames, so the check can see them.
#include <cstdint>
#include <cstring>

#include "harness.hpp"
#include "quadfx/app/control_loop.hpp"
#include "quadfx/boards/stm32f405.hpp"
#include "quadfx/drivers/stm32f4.hpp"
#include "quadfx/fw/robot.hpp"
#include "quadfx/hal/board.hpp"
#include "quadfx/link/protocol.hpp"

namespace {

namespace app = quadfx::app;
namespace fw = quadfx::fw;
namespace hal = quadfx::hal;
namespace ql = quadfx::link;
namespace st = quadfx::drivers::stm32;

constexpr std::uint32_t kPreemptedPerPhase = 50000;  // 100,000 in the two phases

std::uint32_t g_rng = 0x12345678u;
std::uint32_t rnd() noexcept {  // xorshift32
  g_rng ^= g_rng << 13;
  g_rng ^= g_rng >> 17;
  g_rng ^= g_rng << 5;
  return g_rng;
}

// ---- frames carrying one key in every field
float q_of(std::uint32_t key, int j) noexcept { return fw::kGo1.default_q_rad[j] + static_cast<float>(key) * 0x1p-14f; }
float qd_of(std::uint32_t key) noexcept { return static_cast<float>(key) * 0x1p-10f; }
float vx_of(std::uint32_t key) noexcept { return static_cast<float>(key) * 0x1p-11f; }

void fill(ql::SensorFrame& f, std::uint32_t k) noexcept {
  const std::uint32_t key = k & 1023u;
  f.tick = k;
  f.flags = 0;
  f.sensors = fw::Sensors{};
  for (int j = 0; j < fw::kNumJoints; ++j) {
    f.sensors.q_rad[j] = q_of(key, j);
    f.sensors.qd_rad_s[j] = qd_of(key);
  }
  f.sensors.omega_body_rad_s[0] = qd_of(key);
  f.commands = fw::Commands{};
  f.commands.vx_mps = vx_of(key);
  f.commands.vy_mps = -vx_of(key);
  f.gait_raw = static_cast<std::uint8_t>(f.commands.gait);
}

/// True when every field carries the key of commands.vx.
bool whole(const fw::Sensors& s, const fw::Commands& c) noexcept {
  const auto key = static_cast<std::uint32_t>(c.vx_mps * 2048.0f);
  bool ok = key < 1024u && c.vx_mps == vx_of(key) && c.vy_mps == -vx_of(key) && s.omega_body_rad_s[0] == qd_of(key);
  for (int j = 0; j < fw::kNumJoints; ++j) ok = ok && s.q_rad[j] == q_of(key, j) && s.qd_rad_s[j] == qd_of(key);
  return ok;
}

class CheckingController final : public fw::Controller {
 public:
  void reset() noexcept override {}
  void step(const fw::Sensors& s, const fw::Commands& c, fw::Actuation& out) noexcept override {
    if (whole(s, c)) ++whole_;
    else ++torn_;
    for (int j = 0; j < fw::kNumJoints; ++j) {
      out.q_des_rad[j] = s.q_rad[j];
      out.qd_des_rad_s[j] = 0.0f;
      out.kp_nm_rad[j] = 20.0f;
      out.kd_nm_s_rad[j] = 0.5f;
      out.tau_ff_nm[j] = 0.0f;
    }
  }
  const fw::Telemetry& telemetry() const noexcept override { return telemetry_; }
  volatile std::uint32_t whole_ = 0, torn_ = 0;

 private:
  fw::Telemetry telemetry_{};
};

CheckingController g_ctrl;
app::ControlLoop g_loop(g_ctrl, fw::kGo1, nullptr, nullptr);

enum class Phase : std::uint8_t { Idle, A, B, Control };
volatile Phase g_phase = Phase::Idle;
volatile std::uint32_t g_irqs = 0;
volatile bool g_producer_busy = false;  // phase B: the thread is inside receive_async
volatile std::uint32_t g_preempted = 0;
volatile std::uint32_t g_isr_tick = 0;
std::uint32_t g_isr_frame = 0;

// The control: a plain struct both contexts touch, no hand-over.
struct Plain {
  fw::Sensors sensors;
  fw::Commands commands;
};
Plain g_plain{};
volatile std::uint32_t g_plain_torn = 0, g_plain_whole = 0;

/// The next interrupt in lo .. lo + span ns (= instructions at -icount shift=0): a little
/// longer than the interrupt's own work, so the interrupted context progresses, and short
/// enough to land in most of its steps. SysTick counts the 168 MHz core clock.
volatile std::uint32_t g_interval_lo = 5000, g_interval_span = 9000;
void next_interval() noexcept {
  const std::uint32_t ns = g_interval_lo + rnd() % g_interval_span;
  st::systick_restart(static_cast<std::uint32_t>(static_cast<std::uint64_t>(ns) * 168u / 1000u));
}

void isr_feed_one_frame() noexcept {
  ql::SensorFrame f;
  fill(f, ++g_isr_frame);
  std::uint8_t wire[ql::kMaxWireSize];
  const std::size_t n = ql::encode(f, static_cast<std::uint16_t>(g_isr_frame), wire, sizeof wire);
  g_loop.receive_async(wire, n);
}

}  // namespace

extern "C" void SysTick_Handler() noexcept {
  ++g_irqs;
  switch (g_phase) {
    case Phase::A:
      isr_feed_one_frame();
      break;
    case Phase::B:
      if (g_producer_busy) ++g_preempted;
      g_loop.run_period(g_isr_tick = g_isr_tick + 1, false);
      break;
    case Phase::Control:
      if (g_producer_busy) {
        ++g_preempted;
        if (whole(g_plain.sensors, g_plain.commands)) ++g_plain_whole;
        else ++g_plain_torn;
      }
      break;
    case Phase::Idle:
      break;
  }
  next_interval();
}

namespace {

void start_timer() noexcept { st::systick_start_periodic(840u, 0x40u); }
void stop_timer() noexcept { st::systick_stop(); }

std::uint32_t phase_a() noexcept {
  g_interval_lo = 7000;  // the interrupt: a frame encoded and decoded, ~6,000 instructions
  g_interval_span = 7000;
  g_loop.reset();
  g_preempted = 0;
  g_phase = Phase::A;
  start_timer();
  std::uint32_t tick = 0;
  while (g_preempted < kPreemptedPerPhase) {
    const std::uint32_t before = g_irqs;
    g_loop.run_period(++tick, false);
    if (g_irqs != before) g_preempted = g_preempted + 1;
  }
  stop_timer();
  g_phase = Phase::Idle;
  return tick;
}

std::uint32_t phase_b() noexcept {
  g_interval_lo = 4500;  // the interrupt: a period, ~4,000 instructions
  g_interval_span = 7000;
  g_loop.reset();
  g_preempted = 0;
  g_phase = Phase::B;
  start_timer();
  std::uint32_t k = 0;
  std::uint8_t wire[ql::kMaxWireSize];
  while (g_preempted < kPreemptedPerPhase) {
    ql::SensorFrame f;
    fill(f, ++k);
    const std::size_t n = ql::encode(f, static_cast<std::uint16_t>(k), wire, sizeof wire);
    // In chunks, as a UART path hands them over: the period may start between any two.
    for (std::size_t at = 0; at < n;) {
      const std::size_t chunk = 1u + rnd() % 24u;
      const std::size_t len = at + chunk > n ? n - at : chunk;
      g_producer_busy = true;
      g_loop.receive_async(wire + at, len);
      g_producer_busy = false;
      at += len;
    }
  }
  stop_timer();
  g_phase = Phase::Idle;
  return k;
}

}  // namespace

QFX_TEST(period_preempted_by_the_uart_path_never_uses_a_torn_frame) {
  const std::uint32_t whole0 = g_ctrl.whole_, torn0 = g_ctrl.torn_;
  const std::uint32_t periods = phase_a();
  const std::uint32_t used = g_ctrl.whole_ - whole0, torn = g_ctrl.torn_ - torn0;
  hal::log_printf("  A: %lu periods in the thread, %lu preempted by the UART path (SysTick at random), "
                  "%lu frames decoded there, %lu controller steps: %lu whole, %lu torn\n",
                  static_cast<unsigned long>(periods), static_cast<unsigned long>(g_preempted),
                  static_cast<unsigned long>(g_isr_frame), static_cast<unsigned long>(used + torn),
                  static_cast<unsigned long>(used), static_cast<unsigned long>(torn));
  QFX_CHECK(g_preempted >= kPreemptedPerPhase);
  QFX_CHECK(used > periods / 2);  // the periods ran the controller on the frames
  QFX_CHECK_EQ(torn, 0);
}

QFX_TEST(uart_path_preempted_by_the_period_never_hands_over_a_torn_frame) {
  const std::uint32_t whole0 = g_ctrl.whole_, torn0 = g_ctrl.torn_;
  const std::uint32_t tick0 = g_isr_tick;
  const std::uint32_t frames = phase_b();
  const std::uint32_t used = g_ctrl.whole_ - whole0, torn = g_ctrl.torn_ - torn0;
  hal::log_printf("  B: %lu frames fed in chunks in the thread, %lu periods in the interrupt, %lu of them "
                  "started inside receive_async, %lu controller steps: %lu whole, %lu torn\n",
                  static_cast<unsigned long>(frames), static_cast<unsigned long>(g_isr_tick - tick0),
                  static_cast<unsigned long>(g_preempted), static_cast<unsigned long>(used + torn),
                  static_cast<unsigned long>(used), static_cast<unsigned long>(torn));
  QFX_CHECK(g_preempted >= kPreemptedPerPhase);
  QFX_CHECK(used > (g_isr_tick - tick0) / 2);
  QFX_CHECK_EQ(torn, 0);
}

QFX_TEST(a_plain_shared_struct_is_torn_the_check_sees_it) {
  g_interval_lo = 500;
  g_interval_span = 3000;
  g_preempted = 0;
  g_phase = Phase::Control;
  start_timer();
  std::uint32_t k = 0;
  ql::SensorFrame f;
  while (g_preempted < 2000u) {
    fill(f, ++k);
    g_producer_busy = true;
    __asm__ volatile("" ::: "memory");
    g_plain.sensors = f.sensors;  // field by field, as any copy of a struct this size is
    g_plain.commands = f.commands;
    __asm__ volatile("" ::: "memory");
    g_producer_busy = false;
  }
  stop_timer();
  g_phase = Phase::Idle;
  hal::log_printf("  control: %lu reads of a plain struct preempting its writer: %lu whole, %lu torn\n",
                  static_cast<unsigned long>(g_preempted), static_cast<unsigned long>(g_plain_whole),
                  static_cast<unsigned long>(g_plain_torn));
  QFX_CHECK(g_plain_torn > 0);
}

int main() {
  return qfx_test::run_all("preempt");
}
