// Free-running control periods on the stm32f405 (QEMU netduinoplus2): a timer interrupt at
// 50 Hz starts the periods (TIM2 on the chip; SysTick under the emulator, whose TIM2-5 update
// interrupt is unusable: quadfx/drivers/stm32f4.hpp), the adaptive controller runs in PendSV
// (the lowest priority), the frames come in through the producer path (receive_async) from
// the thread, the replies go to a TxRing the thread drains. 20 s: 1,000 periods, every one on
// time (0 overruns, 0 skipped), the controller in Run from the first frame on; the tick's
// instructions reported (the loop's counter is TIM5 counting at the timer clock, 1 GHz in
// QEMU; -icount shift=0: 1 ns per instruction). Then the timer at 40 us, shorter than a
// policy tick: the overruns are seen and counted, and the periods skip to the newest boundary.
#include <cstdint>

#include "harness.hpp"
#include "quadfx/app/board_controller.hpp"
#include "quadfx/app/control_loop.hpp"
#include "quadfx/app/free_running.hpp"
#include "quadfx/app/tx_ring.hpp"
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
namespace board = quadfx::boards::stm32f405;

constexpr std::uint32_t kRateHz = 50;
constexpr std::uint32_t kSeconds = 20;

app::BoardController g_controller;
app::TxRing<4096> g_tx;
app::ControlLoop g_loop(g_controller, fw::kGo1, &app::TxRing<4096>::tx, &g_tx);
app::FreeRunningClock g_clock;
st::Timer g_tim2(st::kTim2Base);
st::Timer g_tim5(st::kTim5Base);

// Per-period figures, written in PendSV (the period's context).
volatile std::uint32_t g_policy_periods = 0, g_policy_ticks_max = 0;
volatile std::uint64_t g_policy_ticks_sum = 0;
volatile std::uint32_t g_other_ticks_max = 0;

std::uint32_t counter32() noexcept { return g_tim5.count(); }  // both contexts: no state

void boundary() noexcept {
  g_clock.on_timer();
  st::pendsv_trigger();
}

}  // namespace

extern "C" void quadfx_irq_handler() {
  if (st::active_exception() != 16u + static_cast<unsigned>(st::kTim2Irq)) return;
  g_tim2.acknowledge();
  boundary();
}
extern "C" void SysTick_Handler() noexcept { boundary(); }

extern "C" void PendSV_Handler() noexcept {
  while (g_clock.run_due(g_loop)) {
    const std::uint32_t total = g_loop.last_telemetry().stages[static_cast<std::size_t>(ql::Stage::Total)];
    if (g_loop.last_output().flags & ql::kActuationFlagPolicyTick) {
      g_policy_periods = g_policy_periods + 1;
      g_policy_ticks_sum = g_policy_ticks_sum + total;
      if (total > g_policy_ticks_max) g_policy_ticks_max = total;
    } else if (total > g_other_ticks_max) {
      g_other_ticks_max = total;
    }
  }
}

namespace {

/// Counter units (TIM5 at the timer clock) to ns = instructions at -icount shift=0.
double instructions(double counts) noexcept { return counts * 1e9 / board::timer_clock_hz(); }

/// The thread until `boundaries` more boundaries: one sensor frame per boundary through the
/// producer path, the transmit ring drained, WFI in between.
std::uint32_t feed_frames(std::uint32_t boundaries, std::uint32_t& frame_tick) noexcept {
  const std::uint32_t end = g_clock.boundaries() + boundaries;
  std::uint32_t seen = g_clock.boundaries(), sent_bytes = 0;
  std::uint8_t wire[ql::kMaxWireSize];
  while (g_clock.boundaries() < end) {
    ql::SensorFrame f;
    f.tick = ++frame_tick;
    f.sensors.q_rad = fw::kGo1.default_q_rad;
    f.commands.vx_mps = 1.0f;
    f.commands.freq_hz = 2.5f;
    const std::size_t n = ql::encode(f, static_cast<std::uint16_t>(frame_tick), wire, sizeof wire);
    g_loop.receive_async(wire, n);
    std::uint8_t b;
    while (g_tx.pop(b)) ++sent_bytes;  // a board writes these to its UART
    __asm__ volatile("cpsid i" ::: "memory");
    if (g_clock.boundaries() == seen) __asm__ volatile("dsb\n wfi" ::: "memory");
    __asm__ volatile("cpsie i\n isb" ::: "memory");
    seen = g_clock.boundaries();
  }
  return sent_bytes;
}

void start(std::uint32_t period_us) noexcept {
  st::pendsv_set_lowest_priority();
  if (board::emulated()) {
    st::systick_start_periodic(board::core_clock_hz() / 1000000u * period_us, 0x40u);
  } else {
    const std::uint32_t psc = board::timer_clock_hz() / 1000000u - 1u;  // 1 MHz counts
    g_tim2.start_periodic(psc, period_us - 1u, st::kTim2Irq, 0x40u);
  }
}
void stop() noexcept {
  g_tim2.stop();
  st::systick_stop();
}

}  // namespace

QFX_TEST(fifty_hertz_for_twenty_seconds_without_an_overrun) {
  g_tim5.start_counter(0);
  g_loop.set_counter(&counter32);
  std::uint32_t frame_tick = 0;
  start(1000000u / kRateHz);
  const std::uint32_t sent = feed_frames(kRateHz * kSeconds, frame_tick);
  stop();
  const double mean = g_policy_periods ? static_cast<double>(g_policy_ticks_sum) / g_policy_periods : 0.0;
  hal::log_printf("  %lu Hz for %lu s: %lu boundaries, %lu periods, %lu overruns, %lu skipped, mode %s; "
                  "%lu controller steps, %lu policy ticks; %lu bytes sent, %lu frames dropped\n",
                  static_cast<unsigned long>(kRateHz), static_cast<unsigned long>(kSeconds),
                  static_cast<unsigned long>(g_clock.boundaries()), static_cast<unsigned long>(g_clock.periods()),
                  static_cast<unsigned long>(g_clock.overruns()), static_cast<unsigned long>(g_clock.skipped()),
                  ql::safety_mode_name(g_loop.mode()),
                  static_cast<unsigned long>(g_loop.counter(ql::StatusCounter::Steps)),
                  static_cast<unsigned long>(g_policy_periods), static_cast<unsigned long>(sent),
                  static_cast<unsigned long>(g_tx.dropped()));
  hal::log_printf("  period (ControlLoop::run_period, in PendSV): policy tick %.0f instructions mean, %.0f max; "
                  "other periods %.0f max\n",
                  instructions(mean), instructions(g_policy_ticks_max), instructions(g_other_ticks_max));
  QFX_CHECK_EQ(g_clock.boundaries(), kRateHz * kSeconds);
  QFX_CHECK_EQ(g_clock.periods(), kRateHz * kSeconds);
  QFX_CHECK_EQ(g_clock.overruns(), 0);
  QFX_CHECK_EQ(g_clock.skipped(), 0);
  QFX_CHECK(g_loop.mode() == ql::SafetyMode::Run);
  QFX_CHECK(g_loop.counter(ql::StatusCounter::Steps) >= kRateHz * kSeconds - 2u);
  QFX_CHECK(g_policy_periods >= kRateHz * kSeconds / fw::Rates::kDecimation - 1u);
  QFX_CHECK(instructions(mean) > 50000.0);  // the networks ran in the period
  QFX_CHECK_EQ(g_tx.dropped(), 0);
}

QFX_TEST(a_timer_faster_than_the_tick_is_seen_as_overruns) {
  const std::uint32_t periods0 = g_clock.periods(), boundaries0 = g_clock.boundaries();
  std::uint32_t frame_tick = 1000000u;
  start(40u);  // 40 us = 40,000 instructions: a policy tick spans three boundaries
  feed_frames(200, frame_tick);
  stop();
  const std::uint32_t periods = g_clock.periods() - periods0, boundaries = g_clock.boundaries() - boundaries0;
  hal::log_printf("  40 us: %lu boundaries, %lu periods, %lu overruns, %lu skipped\n",
                  static_cast<unsigned long>(boundaries), static_cast<unsigned long>(periods),
                  static_cast<unsigned long>(g_clock.overruns()), static_cast<unsigned long>(g_clock.skipped()));
  QFX_CHECK(g_clock.overruns() > 0);
  QFX_CHECK(g_clock.skipped() > 0);
  QFX_CHECK(periods < boundaries);
}

int main() {
  hal::log_printf("free-running on %s: clocks %s, core %lu Hz, timers %lu Hz, controller %s\n", hal::board_name(),
                  board::clock_source(), static_cast<unsigned long>(board::core_clock_hz()),
                  static_cast<unsigned long>(board::timer_clock_hz()), app::kBoardControllerName);
  return qfx_test::run_all("free_running");
}
