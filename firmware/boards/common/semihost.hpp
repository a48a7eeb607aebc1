// ARM semihosting calls (QEMU: -semihosting-config enable=on,target=native).
#pragma once

#include <cstdint>

namespace quadfx::board {

inline std::uint32_t semihost_call(std::uint32_t op, const void* arg) noexcept {
  register std::uint32_t r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

inline constexpr std::uint32_t kSysWrite0 = 0x04;
inline constexpr std::uint32_t kSysExit = 0x18;
inline constexpr std::uint32_t kSysExitExtended = 0x20;
inline constexpr std::uint32_t kAdpStoppedApplicationExit = 0x20026;

}  // namespace quadfx::board
