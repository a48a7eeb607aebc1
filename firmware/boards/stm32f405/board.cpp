// Board stm32f405: STM32F405RG (Cortex-M4F, 1 MiB flash, 128 KiB SRAM + 64 KiB CCM), the chip
// of QEMU's netduinoplus2 (qemu-system-arm -M netduinoplus2).
//
// board_init() (called by the reset handler, firmware/boards/common/startup.cpp, after the
// FPU is on and .data / .bss are set up):
//   1. clocks (RM0090 "Reset and clock control"): HSE on, PLL M = HSE / 1 MHz, N = 336, P = 2
//      (168 MHz), Q = 7 (48 MHz); flash 5 wait states with prefetch and caches (168 MHz at
//      3.3 V); AHB / 1, APB1 / 4 (42 MHz), APB2 / 2 (84 MHz); SYSCLK switched to the PLL. Every
//      wait for a ready flag is bounded: a crystal that does not start leaves the chip on HSI
//      (16 MHz), and an RCC that reads as zero (QEMU models none) leaves the clocks as the
//      emulator fixes them (168 MHz).
//   2. peripheral clocks: GPIOA, USART1, TIM2-5; USART1 (the link) enabled at once: QEMU's
//      model drops bytes that arrive while it is disabled, and the host may send from the start.
//   3. the HAL counter: SysTick on the core clock, free running over 24 bits, no interrupt.
//   4. the timer clock measured against the core clock (TIM5 counting while SysTick counts a
//      known number of core cycles), so the control-period timer is right on silicon and in
//      the emulator alike.
// USART1's pins (PA9 TX, PA10 RX, alternate function 7) are set up too; QEMU ignores GPIO.
#include "quadfx/boards/stm32f405.hpp"

#include "quadfx/drivers/stm32f4.hpp"
#include "quadfx/hal/board.hpp"

namespace quadfx::hal {
void counter_init() noexcept;  // firmware/boards/common/common.cpp: SysTick free running
}  // namespace quadfx::hal

namespace quadfx::boards::stm32f405 {

namespace {
using drivers::stm32::reg32;
constexpr std::uintptr_t kRcc = 0x40023800u;
constexpr std::uintptr_t kRccCr = kRcc + 0x00, kRccPllcfgr = kRcc + 0x04, kRccCfgr = kRcc + 0x08;
constexpr std::uintptr_t kRccAhb1enr = kRcc + 0x30, kRccApb1enr = kRcc + 0x40, kRccApb2enr = kRcc + 0x44;
constexpr std::uintptr_t kFlashAcr = 0x40023C00u;
constexpr std::uintptr_t kGpioA = 0x40020000u;
constexpr std::uint32_t kHseOn = 1u << 16, kHseRdy = 1u << 17, kPllOn = 1u << 24, kPllRdy = 1u << 25;
constexpr std::uint32_t kHsiHz = 16000000u;
constexpr int kReadyPolls = 200000;

std::uint32_t g_core_hz = kTargetSysclkHz;
std::uint32_t g_apb1_hz = kTargetSysclkHz / 4;
std::uint32_t g_apb2_hz = kTargetSysclkHz / 2;
std::uint32_t g_timer_hz = kTargetSysclkHz / 2;
const char* g_source = "pll";

bool wait_set(std::uintptr_t addr, std::uint32_t mask) noexcept {
  for (int i = 0; i < kReadyPolls; ++i)
    if (reg32(addr) & mask) return true;
  return false;
}

void clocks_init() noexcept {
  if (reg32(kRccCr) == 0u) {  // after reset HSION | HSIRDY are set: zero means no RCC
    g_source = "no-rcc";
    return;  // the emulator's clocks: core 168 MHz, as the target tree
  }
  reg32(kRccCr) = reg32(kRccCr) | kHseOn;
  if (!wait_set(kRccCr, kHseRdy)) {
    g_source = "hsi";
    g_core_hz = g_apb1_hz = g_apb2_hz = g_timer_hz = kHsiHz;
    return;
  }
  constexpr std::uint32_t m = kHseHz / 1000000u, n = 336u, p_code = 0u /* P = 2 */, q = 7u;
  reg32(kRccPllcfgr) = m | (n << 6) | (p_code << 16) | (1u << 22) /* HSE source */ | (q << 24);
  reg32(kRccCr) = reg32(kRccCr) | kPllOn;
  if (!wait_set(kRccCr, kPllRdy)) {
    g_source = "hsi";
    g_core_hz = g_apb1_hz = g_apb2_hz = g_timer_hz = kHsiHz;
    return;
  }
  reg32(kFlashAcr) = 5u | (1u << 8) | (1u << 9) | (1u << 10);  // 5 WS, prefetch, I- and D-cache
  // HPRE /1, PPRE1 /4 (code 5), PPRE2 /2 (code 4), then SW = PLL.
  reg32(kRccCfgr) = (reg32(kRccCfgr) & ~0xFCF3u) | (5u << 10) | (4u << 13) | 2u;
  for (int i = 0; i < kReadyPolls && ((reg32(kRccCfgr) >> 2) & 3u) != 2u; ++i) {
  }
}

void peripherals_init() noexcept {
  reg32(kRccAhb1enr) = reg32(kRccAhb1enr) | 1u;                  // GPIOA
  reg32(kRccApb1enr) = reg32(kRccApb1enr) | 0xFu;                // TIM2..TIM5
  reg32(kRccApb2enr) = reg32(kRccApb2enr) | (1u << 4);           // USART1
  // PA9 / PA10: alternate function 7 (USART1).
  reg32(kGpioA + 0x00) = (reg32(kGpioA + 0x00) & ~(0xFu << 18)) | (0xAu << 18);   // MODER: AF
  reg32(kGpioA + 0x24) = (reg32(kGpioA + 0x24) & ~0xFF0u) | (7u << 4) | (7u << 8);  // AFRH
  drivers::stm32::Usart(drivers::stm32::kUsart1Base).init(g_apb2_hz, kLinkBaud);
}

/// TIM5 counts at the timer clock while SysTick counts 2^20 core cycles.
void measure_timer_clock() noexcept {
  drivers::stm32::Timer tim5(drivers::stm32::kTim5Base);
  tim5.start_counter(0);
  const std::uint32_t c0 = tim5.count();
  const std::uint32_t s0 = hal::counter_now();
  constexpr std::uint32_t kCycles = 1u << 20;
  while (hal::counter_elapsed(s0, hal::counter_now()) < kCycles) {
  }
  const std::uint32_t c1 = tim5.count();
  const std::uint32_t s1 = hal::counter_now();
  tim5.stop();
  const std::uint64_t ticks = c1 - c0;
  const std::uint64_t cycles = hal::counter_elapsed(s0, s1);
  if (ticks != 0 && cycles != 0) g_timer_hz = static_cast<std::uint32_t>(ticks * g_core_hz / cycles);
}
}  // namespace

std::uint32_t core_clock_hz() noexcept { return g_core_hz; }
std::uint32_t apb1_clock_hz() noexcept { return g_apb1_hz; }
std::uint32_t apb2_clock_hz() noexcept { return g_apb2_hz; }
std::uint32_t timer_clock_hz() noexcept { return g_timer_hz; }
const char* clock_source() noexcept { return g_source; }
bool emulated() noexcept { return g_source[0] == 'n'; }  // "no-rcc"

}  // namespace quadfx::boards::stm32f405

namespace quadfx::hal {

void board_init() noexcept {
  namespace b = boards::stm32f405;
  b::clocks_init();
  b::peripherals_init();
  counter_init();
  b::measure_timer_clock();
}

const char* board_name() noexcept { return "netduinoplus2 (stm32f405)"; }

}  // namespace quadfx::hal
