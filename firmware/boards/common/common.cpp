// Board-independent parts of the QEMU MPS2 boards: semihosting log/exit, SysTick counter.
#include <cstdint>

#include "quadfx/hal/board.hpp"
#include "semihost.hpp"

// The board this image was built for, recorded in the image (kept by the linker script) so
// that quadfx-hil can refuse an image for another board before starting QEMU.
#ifndef QUADFX_BOARD_NAME
#error "QUADFX_BOARD_NAME: set by firmware/boards/CMakeLists.txt"
#endif
extern "C" __attribute__((section(".quadfx.board"), used)) const char quadfx_board_record[] =
    "quadfx-board=" QUADFX_BOARD_NAME;

extern "C" std::uint32_t __stack_bottom__[];  // mps2.ld
extern "C" std::uint32_t __stack_top__[];

namespace quadfx::hal {

void log_write(const char* s) noexcept { board::semihost_call(board::kSysWrite0, s); }

void exit(int status) noexcept {
  // SYS_EXIT_EXTENDED: QEMU exits with `status` (plain SYS_EXIT only has 0 / 1).
  const std::uint32_t block[2] = {board::kAdpStoppedApplicationExit, static_cast<std::uint32_t>(status)};
  board::semihost_call(board::kSysExitExtended, block);
  // Not reached under QEMU; fall back to the plain call, then spin.
  board::semihost_call(board::kSysExit, reinterpret_cast<const void*>(
                                             status == 0 ? board::kAdpStoppedApplicationExit : 0x20023u));
  for (;;) __asm__ volatile("wfi");
}

namespace {
volatile std::uint32_t& syst_csr() { return *reinterpret_cast<volatile std::uint32_t*>(0xE000E010u); }
volatile std::uint32_t& syst_rvr() { return *reinterpret_cast<volatile std::uint32_t*>(0xE000E014u); }
volatile std::uint32_t& syst_cvr() { return *reinterpret_cast<volatile std::uint32_t*>(0xE000E018u); }
}  // namespace

/// SysTick free running on the processor clock, no interrupt, full 24-bit reload.
void counter_init() noexcept {
  syst_csr() = 0;
  syst_rvr() = 0x00FFFFFFu;
  syst_cvr() = 0;
  syst_csr() = 0x5u;  // CLKSOURCE = processor clock, ENABLE, no TICKINT
}

std::uint32_t counter_now() noexcept { return 0x00FFFFFFu - (syst_cvr() & 0x00FFFFFFu); }

std::uint32_t counter_elapsed(std::uint32_t start, std::uint32_t end) noexcept {
  return (end - start) & 0x00FFFFFFu;
}

namespace {
constexpr std::uint32_t kStackPaint = 0x5AC35AC3u;
}  // namespace

__attribute__((noinline)) void stack_paint() noexcept {
  std::uint32_t* sp;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  for (std::uint32_t* p = __stack_bottom__; p < sp - 32; ++p) *p = kStackPaint;
}

std::uint32_t stack_high_water_bytes() noexcept {
  const std::uint32_t* p = __stack_bottom__;
  while (p < __stack_top__ && *p == kStackPaint) ++p;
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(__stack_top__) -
                                    reinterpret_cast<std::uintptr_t>(p));
}

std::uint32_t stack_size_bytes() noexcept {
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(__stack_top__) -
                                    reinterpret_cast<std::uintptr_t>(__stack_bottom__));
}

}  // namespace quadfx::hal
