// What every board's firmware quadfx-fw does around the loop, whatever its UART
// (firmware/app/board/main.cpp for the MPS2 boards, firmware/boards/<board>/main.cpp): the
// boot self-test, the counter it profiles with, the end-of-session report through the
// board's log. Header only: for firmware images (they link quadfx::hal).
#pragma once

#include <cstddef>
#include <cstdint>

#include "quadfx/app/board_controller.hpp"
#include "quadfx/app/control_loop.hpp"
#include "quadfx/hal/board.hpp"
#include "quadfx/link/protocol.hpp"

// quadfx-fw runs the shipped trained networks (board_controller.hpp, quadfx::weights) or, as
// quadfx-fw-reference, the reference gait: never the example networks.

namespace quadfx::app {

/// The board's 24-bit counter extended to 32 bits (called far more often than once a wrap;
/// one context only: lock-step firmware calls it from the thread).
inline std::uint32_t counter32() noexcept {
  static std::uint32_t last = 0, high = 0;
  const std::uint32_t now = hal::counter_now();
  if (now < last) high += 0x01000000u;
  last = now;
  return high | now;
}

/// Boot self-test: the networks against their golden vectors, logged; no Run on a mismatch.
inline void boot_self_test(ControlLoop& loop) noexcept {
  const SelfTestResult st = board_self_test();
  loop.refuse_run(st.failures());
  hal::log_printf("quadfx-fw: self-test policy %lu/%lu, estimator %lu/%lu golden steps match%s\n",
                  static_cast<unsigned long>(st.policy_steps - st.policy_mismatches),
                  static_cast<unsigned long>(st.policy_steps),
                  static_cast<unsigned long>(st.estimator_steps - st.estimator_mismatches),
                  static_cast<unsigned long>(st.estimator_steps),
                  st.failures() ? ": MISMATCH, Run refused (damping output)" : "");
}

/// The session's end: periods, mode, every status counter (the board's UART counts are the
/// caller's), then the stack high-water mark.
inline void log_session_counters(const ControlLoop& loop) noexcept {
  hal::log_printf("quadfx-fw: stop after %lu periods, mode %s\n",
                  static_cast<unsigned long>(loop.counter(link::StatusCounter::Periods)),
                  link::safety_mode_name(loop.mode()));
  for (std::size_t i = 0; i < link::kNumStatusCounters; ++i) {
    hal::log_printf("quadfx-fw: counter %s=%lu\n", link::status_counter_name(static_cast<link::StatusCounter>(i)),
                    static_cast<unsigned long>(loop.counters()[i]));
  }
}
inline void log_stack_high_water() noexcept {
  hal::log_printf("quadfx-fw: stack_high_water_bytes=%lu of %lu\n",
                  static_cast<unsigned long>(hal::stack_high_water_bytes()),
                  static_cast<unsigned long>(hal::stack_size_bytes()));
}

}  // namespace quadfx::app
