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

}  // namespace quadfx::drivers
