// The board surface the firmware and the target tests use: init, log output, exit, and an
// instruction/cycle counter. One implementation per board under firmware/boards/<board>/
// (mps2-an386 = Cortex-M4F, mps2-an500 = Cortex-M7, host = the build machine).
// Drivers (e.g. the CMSDK UART of the serial link) extend this surface in their own headers.
//
// No heap, no exceptions. log_* never allocate (a fixed stack buffer, then the board's
// write: semihosting SYS_WRITE0 on the QEMU boards, stdout on the host).
#pragma once

#include <cstdarg>
#include <cstdint>

namespace quadfx::hal {

/// Clocks, FPU, counter. Called once by the reset handler before constructors and main().
void board_init() noexcept;

/// Board name, e.g. "mps2-an386".
const char* board_name() noexcept;

/// Write a NUL-terminated string as is.
void log_write(const char* s) noexcept;

/// printf-like formatting into a fixed 256-byte buffer (longer lines are truncated).
/// Supports %d %i %u %x %X %c %s %% with optional l / ll, width, '0' and '-' flags, and
/// %f / %.Nf (N <= 9, |value| < 9.2e18). Returns the number of characters written.
int log_printf(const char* fmt, ...) noexcept __attribute__((format(printf, 1, 2)));
int log_vprintf(const char* fmt, std::va_list ap) noexcept;

/// Format into buf (capacity n, always NUL-terminated when n > 0); same conversions.
int format(char* buf, int n, const char* fmt, ...) noexcept __attribute__((format(printf, 3, 4)));
int vformat(char* buf, int n, const char* fmt, std::va_list ap) noexcept;

/// Stop the program with a status (QEMU: semihosting SYS_EXIT_EXTENDED -> QEMU's exit code).
[[noreturn]] void exit(int status) noexcept;

// ---- counter ----
// QEMU boards: SysTick on the processor clock (25 MHz, 40 ns per tick), free running over
// 24 bits. Under `qemu-system-arm -icount shift=N` each instruction takes 2^N ns of virtual
// time, so ticks = instructions * 2^N / 40, deterministically (see kernels/README.md).
// Host: a monotonic nanosecond clock / 40 (so the same arithmetic gives "ns").

/// Current counter value, counting UP (modulo 2^24 on the QEMU boards, 2^32 on the host).
std::uint32_t counter_now() noexcept;
/// Ticks from start to end, wrap-safe for intervals shorter than one wrap.
std::uint32_t counter_elapsed(std::uint32_t start, std::uint32_t end) noexcept;

/// Stack use: stack_paint() fills the free stack below the caller with a pattern (call it
/// first in main); stack_high_water_bytes() is then the deepest use since, measured from the
/// top of the stack. The host board has no painted stack: 0.
void stack_paint() noexcept;
std::uint32_t stack_high_water_bytes() noexcept;
std::uint32_t stack_size_bytes() noexcept;
/// Nanoseconds of (virtual) time per tick: 40 on the QEMU MPS2 boards and the host.
inline constexpr std::uint32_t kCounterNsPerTick = 40;
/// The same for every board: a board whose counter runs at another rate defines
/// QUADFX_COUNTER_NS_PER_TICK (its board.cmake; the stm32f405: SysTick at the 168 MHz core
/// clock, 1e9 / 168e6 ns). Instructions under -icount shift=N: ticks * this / 2^N.
#ifndef QUADFX_COUNTER_NS_PER_TICK
#define QUADFX_COUNTER_NS_PER_TICK 40.0
#endif
inline constexpr double kCounterNsPerTickExact = QUADFX_COUNTER_NS_PER_TICK;

}  // namespace quadfx::hal
