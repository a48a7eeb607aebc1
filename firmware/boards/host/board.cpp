// The host "board": stdout log, std::exit, steady_clock counter (40 ns ticks like the MPS2
// SysTick, so the same arithmetic applies; not deterministic).
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "quadfx/hal/board.hpp"

namespace quadfx::hal {

void board_init() noexcept {}
const char* board_name() noexcept { return "host"; }
void log_write(const char* s) noexcept {
  std::fputs(s, stdout);
  std::fflush(stdout);
}
void exit(int status) noexcept { std::exit(status); }

std::uint32_t counter_now() noexcept {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                      std::chrono::steady_clock::now().time_since_epoch())
                      .count();
  return static_cast<std::uint32_t>(ns / kCounterNsPerTick);
}
std::uint32_t counter_elapsed(std::uint32_t start, std::uint32_t end) noexcept { return end - start; }

void stack_paint() noexcept {}
std::uint32_t stack_high_water_bytes() noexcept { return 0; }
std::uint32_t stack_size_bytes() noexcept { return 0; }

}  // namespace quadfx::hal
