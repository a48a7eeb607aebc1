// Board stm32f405 (STM32F405RG; QEMU -M netduinoplus2): what a firmware needs to know about
// this board beyond the HAL (quadfx/hal/board.hpp). The HAL counter is SysTick on the core
// clock (24 bits, counting up, core_clock_hz() per second).
#pragma once

#include <cstdint>

namespace quadfx::boards::stm32f405 {

/// The board's crystal (HSE). Netduino Plus 2: 25 MHz; change it for another board.
inline constexpr std::uint32_t kHseHz = 25000000u;
/// The clock tree board_init() sets up: SYSCLK 168 MHz from the PLL, AHB 168, APB1 42
/// (its timers 84), APB2 84 MHz.
inline constexpr std::uint32_t kTargetSysclkHz = 168000000u;

/// The link: USART1 (PA9 TX, PA10 RX; QEMU's first -serial) at this baud, enabled by
/// board_init() before anything else can take time.
inline constexpr std::uint32_t kLinkBaud = 921600u;

/// The core clock after board_init(): 168 MHz with the PLL running, or under an emulator
/// without an RCC model (QEMU's netduinoplus2 clocks the core at 168 MHz); 16 MHz (HSI) when
/// the RCC answers but the crystal or the PLL did not start.
std::uint32_t core_clock_hz() noexcept;
/// APB2 (USART1, USART6) and APB1 peripheral clocks, and the APB1 timer clock (TIM2-5).
std::uint32_t apb2_clock_hz() noexcept;
std::uint32_t apb1_clock_hz() noexcept;
/// The input clock of TIM2-5, measured by board_init() against the core clock (SysTick):
/// 84 MHz on silicon with the PLL, whatever the emulator's timer model runs at in QEMU.
std::uint32_t timer_clock_hz() noexcept;
/// What board_init() found: "pll" (168 MHz from HSE), "hsi" (the crystal did not start), or
/// "no-rcc" (the RCC reads as zero: an emulator).
const char* clock_source() noexcept;
/// True under an emulator (no RCC): its timer model needs Timer::restart() after each update.
bool emulated() noexcept;

}  // namespace quadfx::boards::stm32f405
