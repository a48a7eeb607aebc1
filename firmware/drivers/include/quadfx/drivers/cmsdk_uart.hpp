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
// Polling, no interrupts: the control loop drains RX between periods. No heap.
#pragma once

#include <cstddef>
#include <cstdint>

namespace quadfx::drivers {

inline constexpr std::uintptr_t kMps2Uart0Base = 0x40004000u;
inline constexpr std::uint32_t kMps2PclkHz = 25000000u;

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

  /// RX overruns seen (bytes lost because the previous one was not read in time).
  std::uint32_t rx_overruns() const noexcept { return rx_overruns_; }

 private:
  volatile std::uint32_t& reg(std::uintptr_t offset) const noexcept {
    return *reinterpret_cast<volatile std::uint32_t*>(base_ + offset);
  }
  void check_overrun() noexcept;

  std::uintptr_t base_;
  std::uint32_t rx_overruns_ = 0;
};

}  // namespace quadfx::drivers
