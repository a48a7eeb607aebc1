// Instruction counting under QEMU -icount on the boards' SysTick counter.
//
// With `-icount shift=N` every guest instruction advances virtual time by 2^N ns. SysTick
// runs at the board's processor clock: 25 MHz (40 ns per tick) on mps2-an386 / mps2-an500,
// 20 MHz (50 ns) on mps2-an505, 32 MHz (31.25 ns) on mps3-an547. Neither N nor the clock is assumed: calibrate() times a loop of
// exactly 200,000 instructions (100,000 iterations of subs + bne) and takes
//     instructions per tick = 200,000 / ticks
// (40 / 2^N on mps2-an386, 50 / 2^N on mps2-an505, 31.25 / 2^N on mps3-an547; the counts are
// deterministic run to run), snapped to the nearest of clock period / 2^N for the three clocks and N in 0..8 when within
// 1 % (the counter reads around the loop add a few instructions). Without -icount the ratio
// is whatever the host's speed gives; `detected` is then false and the figures meaningless.
#pragma once

#include <cstdint>

#include "quadfx/hal/board.hpp"

namespace qfx_icount {

struct Calibration {
  double instr_per_tick = 0.0;  // instructions per counter tick
  std::uint32_t ticks = 0;      // ticks of the 200,000-instruction loop
  double ns_per_tick = 0.0;     // the counter's period found (50, 40 or 31.25), 0 if none fitted
  int shift = -1;               // the -icount shift found, -1 if none fitted
  bool detected = false;
};

/// Times the 200,000-instruction loop. Call once at start-up.
inline Calibration calibrate() noexcept {
  std::uint32_t n = 100000;
  const std::uint32_t t0 = quadfx::hal::counter_now();
  __asm__ volatile("1: subs %0, %0, #1\n bne 1b\n" : "+r"(n) : : "cc");
  const std::uint32_t ticks = quadfx::hal::counter_elapsed(t0, quadfx::hal::counter_now());
  Calibration c;
  c.ticks = ticks;
  c.instr_per_tick = ticks > 0 ? 200000.0 / static_cast<double>(ticks) : 0.0;
  // 20, 25, 32 MHz (the QEMU MPS boards), and the board's own counter period (hal/board.hpp:
  // SysTick on the core clock of the STM32F405, 168 MHz).
  const double periods_ns[4] = {50.0, 40.0, 31.25, quadfx::hal::kCounterNsPerTickExact};
  for (double period : periods_ns) {
    for (int shift = 0; shift <= 8; ++shift) {
      const double want = period / static_cast<double>(1 << shift);
      if (c.instr_per_tick > 0.99 * want && c.instr_per_tick < 1.01 * want) {
        c.instr_per_tick = want;
        c.ns_per_tick = period;
        c.shift = shift;
        c.detected = true;
        return c;
      }
    }
  }
  return c;
}

/// The counter's clock in MHz (20, 25, 32), 0 when not detected.
inline double clock_mhz(const Calibration& c) noexcept { return c.ns_per_tick > 0.0 ? 1000.0 / c.ns_per_tick : 0.0; }

/// Counter ticks -> instructions.
inline double instructions(const Calibration& c, double ticks) noexcept { return ticks * c.instr_per_tick; }

}  // namespace qfx_icount
