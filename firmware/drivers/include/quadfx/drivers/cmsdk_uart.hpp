// Driver for the ARM CMSDK APB UART (Cortex-M System Design Kit TRM, ARM DDI 0479), the UART
// of the MPS2 boards: mps2-an386 / mps2-an500 UART0 at 0x40004000 (QEMU: chardev serial0).
//
// Registers (32-bit, offsets from the base):
//   0x00 DATA      [7:0] received byte (read) / byte to send (write)
//   0x04 STATE     bit0 TX buffer full, bit1 RX buffer full, bit2 TX overrun, bit3 RX overrun
//                  (overrun bits are write-1-to-clear)
//   0x08 CTRL      bit0 TX enable, bit1 RX enable, bit2 TX int, bit3 RX int,
//                  bit4 TX overrun int, bit5 RX overrun int, bit6 high-speed test mode
//   0x0C INTSTATUS read: bit0 TX, bit1 RX, bit2 TX overrun, bit3 RX overrun; write 1 to clear
//   0x10 BAUDDIV   baud = PCLK / BAUDDIV, BAUDDIV >= 16
// Both buffers hold one byte. QEMU's model applies back-pressure to its character backend
// (it accepts a new byte only when RX is empty), so a polling reader loses nothing there; on
// silicon a slow reader loses bytes and the RX overrun count says how many times.
//
// Two ways to receive: polling (try_read / read_available), or interrupt driven: enable_rx_irq()
// and call on_rx_irq() from the UART's RX interrupt, which moves bytes into a ring buffer the
// main loop drains with ring_read(). wait_for_rx() sleeps (WFI) until a byte is in the ring:
// in QEMU this keeps the vCPU from hammering the UART registers, which slows the emulator's
// I/O thread (polling is ~2x slower per byte there). Transmit is always polling. No heap.
//
// MPS2 interrupt numbers (QEMU hw/arm/mps2.c, AN385/AN386/AN500): UART0 RX 0, TX 1; UART1 RX 2,
// TX 3; UART2 RX 4, TX 5; combined overrun 12.
#pragma once

#include <cstddef>
#include <cstdint>

#include "quadfx/drivers/rx_ring.hpp"

namespace quadfx::drivers {

inline constexpr std::uintptr_t kMps2Uart0Base = 0x40004000u;
inline constexpr std::uint32_t kMps2PclkHz = 25000000u;
inline constexpr int kMps2Uart0RxIrq = 0;

class CmsdkUart {
 public:
  static constexpr std::uint32_t kStateTxFull = 1u << 0;
  static constexpr std::uint32_t kStateRxFull = 1u << 1;
  static constexpr std::uint32_t kStateTxOverrun = 1u << 2;
  static constexpr std::uint32_t kStateRxOverrun = 1u << 3;
  static constexpr std::uint32_t kCtrlTxEnable = 1u << 0;
  static constexpr std::uint32_t kCtrlRxEnable = 1u << 1;

  explicit constexpr CmsdkUart(std::uintptr_t base) noexcept : base_(base) {}

  /// Enables TX and RX without interrupts at `baud` (BAUDDIV = pclk / baud, at least 16).
  void init(std::uint32_t pclk_hz, std::uint32_t baud) noexcept;

  /// Reads one byte if one is waiting.
  bool try_read(std::uint8_t& byte) noexcept;
  /// Reads what is waiting, up to `capacity` bytes; returns the count (0: nothing waiting).
  std::size_t read_available(std::uint8_t* out, std::size_t capacity) noexcept;
  /// Sends `size` bytes, waiting for the TX buffer before each.
  void write(const std::uint8_t* data, std::size_t size) noexcept;

  /// Interrupt-driven reception: RX interrupt enabled in the UART and in the NVIC.
  void enable_rx_irq(int irq) noexcept;
  /// Call from the RX interrupt handler: moves the waiting byte(s) into the ring.
  void on_rx_irq() noexcept;
  /// Bytes from the ring, up to `capacity`; returns the count.
  std::size_t ring_read(std::uint8_t* out, std::size_t capacity) noexcept;
  /// Sleeps until the ring holds a byte (returns at once if it does).
  void wait_for_rx() noexcept;
  /// Sleeps until a 0x00 (a frame delimiter of the link) or half a ring of bytes has arrived
  /// since the last ring_read(), so the loop decodes whole frames, not byte by byte.
  void wait_for_delimiter() noexcept;
  /// Bytes lost because the ring was full.
  std::uint32_t ring_overflows() const noexcept { return ring_.overflows(); }

  /// RX overruns seen (bytes lost because the previous one was not read in time).
  std::uint32_t rx_overruns() const noexcept { return rx_overruns_; }

 private:
  volatile std::uint32_t& reg(std::uintptr_t offset) const noexcept {
    return *reinterpret_cast<volatile std::uint32_t*>(base_ + offset);
  }
  void check_overrun() noexcept;

  std::uintptr_t base_;
  std::uint32_t rx_overruns_ = 0;
  RxRing ring_{};
};

}  // namespace quadfx::drivers
