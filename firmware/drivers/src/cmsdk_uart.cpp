#include "quadfx/drivers/cmsdk_uart.hpp"

namespace quadfx::drivers {

namespace {
constexpr std::uintptr_t kData = 0x00;
constexpr std::uintptr_t kState = 0x04;
constexpr std::uintptr_t kCtrl = 0x08;
constexpr std::uintptr_t kIntStatus = 0x0C;
constexpr std::uintptr_t kBaudDiv = 0x10;
}  // namespace

void CmsdkUart::init(std::uint32_t pclk_hz, std::uint32_t baud) noexcept {
  reg(kCtrl) = 0;
  std::uint32_t div = baud ? pclk_hz / baud : 16u;
  if (div < 16u) div = 16u;
  reg(kBaudDiv) = div;
  reg(kState) = kStateTxOverrun | kStateRxOverrun;  // write-1-to-clear
  reg(kIntStatus) = 0xFu;
  reg(kCtrl) = kCtrlTxEnable | kCtrlRxEnable;
  rx_overruns_ = 0;
}

void CmsdkUart::check_overrun() noexcept {
  if (reg(kState) & kStateRxOverrun) {
    ++rx_overruns_;
    reg(kState) = kStateRxOverrun;
  }
}

bool CmsdkUart::try_read(std::uint8_t& byte) noexcept {
  if (!(reg(kState) & kStateRxFull)) return false;
  byte = static_cast<std::uint8_t>(reg(kData) & 0xFFu);
  check_overrun();
  return true;
}

std::size_t CmsdkUart::read_available(std::uint8_t* out, std::size_t capacity) noexcept {
  std::size_t n = 0;
  while (n < capacity && try_read(out[n])) ++n;
  return n;
}

void CmsdkUart::write(const std::uint8_t* data, std::size_t size) noexcept {
  for (std::size_t i = 0; i < size; ++i) {
    while (reg(kState) & kStateTxFull) {
    }
    reg(kData) = data[i];
  }
}

void CmsdkUart::enable_rx_irq(int irq) noexcept {
  reg(kIntStatus) = 0xFu;
  reg(kCtrl) = reg(kCtrl) | (1u << 3);  // RX interrupt enable
  volatile std::uint32_t* nvic_iser = reinterpret_cast<volatile std::uint32_t*>(0xE000E100u);
  nvic_iser[irq / 32] = 1u << (irq % 32);
  // A byte that arrived before the enable raised no interrupt (the UART only flags bytes
  // received while RX interrupts are on) and blocks the next one: take it now.
  __asm__ volatile("cpsid i" ::: "memory");
  on_rx_irq();
  __asm__ volatile("cpsie i\n isb" ::: "memory");
}

void CmsdkUart::on_rx_irq() noexcept {
  reg(kIntStatus) = 1u << 1;  // clear RX before reading, so a byte arriving after is not lost
  while (reg(kState) & kStateRxFull) ring_.push(static_cast<std::uint8_t>(reg(kData) & 0xFFu));
  check_overrun();
}

std::size_t CmsdkUart::ring_read(std::uint8_t* out, std::size_t capacity) noexcept {
  return ring_.read(out, capacity);
}

void CmsdkUart::wait_for_rx() noexcept {
  // Interrupts off while checking, so an interrupt between the check and WFI still wakes it
  // (WFI wakes on a pending interrupt even with PRIMASK set).
  // A byte waiting in the UART without a pending interrupt is taken directly instead of
  // sleeping on it (belt and braces: the UART would hold further bytes back forever).
  __asm__ volatile("cpsid i" ::: "memory");
  if (ring_.empty()) {
    if (reg(kState) & kStateRxFull) on_rx_irq();
    else __asm__ volatile("dsb\n wfi" ::: "memory");
  }
  __asm__ volatile("cpsie i\n isb" ::: "memory");
}

void CmsdkUart::wait_for_delimiter() noexcept {
  for (;;) {
    __asm__ volatile("cpsid i" ::: "memory");
    const bool ready = ring_.frame_ready();
    if (!ready) {
      if (reg(kState) & kStateRxFull) on_rx_irq();
      else __asm__ volatile("dsb\n wfi" ::: "memory");
    }
    __asm__ volatile("cpsie i\n isb" ::: "memory");
    if (ready) return;
  }
}

}  // namespace quadfx::drivers
