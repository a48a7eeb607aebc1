// Drivers for the STM32F405/407 peripherals the quadfx firmware uses (RM0090, the STM32F4
// reference manual): USART (interrupt-driven receive into a ring, polled transmit), a
// general-purpose timer TIM2-5 as the control-period interrupt, and the NVIC. No heap.
//
// Addresses and interrupt numbers (RM0090 memory map and vector table; the same in QEMU's
// netduinoplus2, hw/arm/stm32f405_soc.c): USART1 0x40011000 IRQ 37 (APB2; QEMU's first
// -serial), USART2 0x40004400 IRQ 38; TIM2 0x40000000 IRQ 28, TIM3 0x40000400 IRQ 29,
// TIM4 0x40000800 IRQ 30, TIM5 0x40000C00 IRQ 50 (APB1 timers).
//
// USART registers: SR 0x00 (bit5 RXNE, bit7 TXE, bit3 ORE), DR 0x04, BRR 0x08 (the
// peripheral clock / baud, mantissa.fraction in 16ths), CR1 0x0C (bit13 UE, bit3 TE, bit2 RE,
// bit5 RXNEIE). Timer registers: CR1 0x00 (bit0 CEN), DIER 0x0C (bit0 UIE), SR 0x10 (bit0
// UIF, write 0 to clear), EGR 0x14 (bit0 UG), CNT 0x24, PSC 0x28, ARR 0x2C.
//
// QEMU 7.2's models: the USART raises its interrupt when a byte arrives with RXNEIE set (not
// when RXNEIE is set with a byte already waiting: enable_rx_irq() takes that byte itself) and
// applies back-pressure to its character backend (one byte at a time) but DROPS what arrives
// while UE or RE is clear (so the link's USART is enabled first thing), TXE is always set
// (transmission is synchronous); the timer counts the emulator's virtual clock at its own
// input clock (1 GHz; CNT reads right), but its update interrupt is unusable: at an update
// with UIE set it pulses the interrupt and re-arms its alarm at the time that just expired
// (stm32f2xx_timer_interrupt calls set_alarm(s, s->hit_time)), so the emulator spins in the
// timer callback (17 updates of a 50 Hz TIM2 in 3 s of wall time, the vCPU starved; later
// QEMU re-arms from the current time). Under the emulator the firmware therefore takes its
// period interrupt from SysTick (board::emulated()); RCC is not modelled
// (reads as zero), so board.cpp's clock bring-up times out there and keeps the emulator's
// fixed 168 MHz.
#pragma once

#include <cstddef>
#include <cstdint>

#include "quadfx/drivers/rx_ring.hpp"

namespace quadfx::drivers::stm32 {

inline constexpr std::uintptr_t kUsart1Base = 0x40011000u;
inline constexpr std::uintptr_t kUsart2Base = 0x40004400u;
inline constexpr int kUsart1Irq = 37;
inline constexpr int kUsart2Irq = 38;
inline constexpr std::uintptr_t kTim2Base = 0x40000000u;
inline constexpr std::uintptr_t kTim3Base = 0x40000400u;
inline constexpr std::uintptr_t kTim4Base = 0x40000800u;
inline constexpr std::uintptr_t kTim5Base = 0x40000C00u;
inline constexpr int kTim2Irq = 28;
inline constexpr int kTim3Irq = 29;
inline constexpr int kTim4Irq = 30;
inline constexpr int kTim5Irq = 50;

inline volatile std::uint32_t& reg32(std::uintptr_t addr) noexcept {
  return *reinterpret_cast<volatile std::uint32_t*>(addr);
}

// ---- NVIC and the system exceptions (ARMv7-M)
/// Enables interrupt `irq` at `priority` (0 = highest; the top 4 bits are implemented).
void nvic_enable(int irq, std::uint8_t priority) noexcept;
void nvic_disable(int irq) noexcept;
/// PendSV at the lowest priority (the period's context in free-running mode).
void pendsv_set_lowest_priority() noexcept;
inline void pendsv_trigger() noexcept { reg32(0xE000ED04u) = 1u << 28; }  // ICSR.PENDSVSET
/// The active exception number (IPSR): 16 + IRQ in an interrupt handler, 0 in thread mode.
inline std::uint32_t active_exception() noexcept {
  std::uint32_t ipsr;
  __asm__ volatile("mrs %0, ipsr" : "=r"(ipsr));
  return ipsr & 0x1FFu;
}

/// SysTick as a periodic interrupt (SysTick_Handler) every `reload` core clocks (at most
/// 2^24), at `priority`; it then no longer serves as the HAL's free-running counter.
void systick_start_periodic(std::uint32_t reload, std::uint8_t priority) noexcept;
/// A new interval, counted from now.
void systick_restart(std::uint32_t reload) noexcept;
void systick_stop() noexcept;

// ---- USART
class Usart {
 public:
  explicit constexpr Usart(std::uintptr_t base) noexcept : base_(base) {}

  /// 8N1, TX and RX enabled; BRR = pclk / baud (16x oversampling). Does not disable the
  /// USART on the way, so it may be called again (board_init enables the link's USART first
  /// thing: QEMU's model drops bytes that arrive while it is disabled).
  void init(std::uint32_t pclk_hz, std::uint32_t baud) noexcept;
  /// Sends `size` bytes, waiting for TXE before each (thread context).
  void write(const std::uint8_t* data, std::size_t size) noexcept;
  void write_byte(std::uint8_t b) noexcept;

  /// Interrupt-driven reception: RXNE interrupt in the USART and the NVIC.
  void enable_rx_irq(int irq, std::uint8_t priority) noexcept;
  /// From the USART's interrupt handler: the waiting byte into the ring.
  void on_irq() noexcept;
  /// Bytes from the ring (thread), up to `capacity`.
  std::size_t ring_read(std::uint8_t* out, std::size_t capacity) noexcept;
  /// Sleeps (WFI) until a 0x00 (a link frame delimiter) or half a ring arrived since the last
  /// ring_read().
  void wait_for_delimiter() noexcept;
  std::uint32_t ring_overflows() const noexcept { return ring_.overflows(); }
  std::uint32_t rx_overruns() const noexcept { return rx_overruns_; }

 private:
  volatile std::uint32_t& reg(std::uintptr_t off) const noexcept { return reg32(base_ + off); }
  void take_waiting() noexcept;

  std::uintptr_t base_;
  std::uint32_t rx_overruns_ = 0;
  RxRing ring_{};
};

// ---- general-purpose timer TIM2-5: the control-period interrupt
class Timer {
 public:
  explicit constexpr Timer(std::uintptr_t base) noexcept : base_(base) {}
  /// Update interrupt every (psc + 1) * (arr + 1) input clocks, counter started; the NVIC
  /// line `irq` enabled at `priority`.
  void start_periodic(std::uint32_t psc, std::uint32_t arr, int irq, std::uint8_t priority) noexcept;
  /// Free-running counter without interrupt (psc + 1 input clocks per count).
  void start_counter(std::uint32_t psc) noexcept;
  /// A new period length, effective from the next update.
  void set_reload(std::uint32_t arr) noexcept { reg(0x2C) = arr; }
  /// Restarts the count from 0 now (EGR.UG): the next update arr + 1 counts from now. The
  /// emulator needs it after every update (QEMU 7.2's model arms its alarm only when the
  /// count is (re)started: without it a periodic timer stops); on silicon it adds the
  /// interrupt's latency to the period, so it is called there only for a one-off interval.
  void restart() noexcept { reg(0x14) = 1u; }
  void stop() noexcept;
  /// From the timer's interrupt handler: clears the update flag; true if it was set.
  bool acknowledge() noexcept;
  std::uint32_t count() const noexcept { return reg(0x24); }

 private:
  volatile std::uint32_t& reg(std::uintptr_t off) const noexcept { return reg32(base_ + off); }
  std::uintptr_t base_;
};

}  // namespace quadfx::drivers::stm32
