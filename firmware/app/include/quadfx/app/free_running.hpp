// Free-running control periods driven by a hardware timer, with overrun detection.
//
//   timer interrupt (high priority, short):   clock.on_timer()   one period boundary
//   period context (a low-priority interrupt the timer pends, or the thread):
//                                              clock.run_due(loop)  runs the period if due
//
// Period k is due at boundary k. An overrun is a period that was due to start before the one
// in progress finished: seen when a period ends (boundaries passed while it ran) or starts
// (more than one boundary since the last start). It is counted and handled by skipping: the
// next period runs once, for the newest boundary (the loop's watchdog then sees the frames
// that period finds, as after any late period); the boundaries skipped are counted too.
//
// Contexts: on_timer() in the timer interrupt only; run_due() in one period context only;
// the accessors anywhere (single words). No heap, no blocking, no lock.
#pragma once

#include <cstdint>

#include "quadfx/app/control_loop.hpp"
#include "quadfx/app/shared_word.hpp"

namespace quadfx::app {

class FreeRunningClock {
 public:
  /// Timer interrupt: one period boundary.
  void on_timer() noexcept {
    boundaries_.store(boundaries_.load(std::memory_order_relaxed) + 1u, std::memory_order_release);
  }

  /// Period context: when a boundary passed since the last period, runs one period for the
  /// newest (run_period(tick, false), tick = the boundary's number) and returns true.
  bool run_due(ControlLoop& loop) noexcept {
    const std::uint32_t due = boundaries_.load(std::memory_order_acquire);
    if (due == started_) return false;
    const std::uint32_t behind = due - started_;
    if (behind > 1u) {  // boundaries passed without a period: the last one overran into them
      skipped_.store(skipped_.load(std::memory_order_relaxed) + (behind - 1u), std::memory_order_relaxed);
    }
    started_ = due;
    loop.run_period(due, false);
    periods_.store(periods_.load(std::memory_order_relaxed) + 1u, std::memory_order_relaxed);
    if (boundaries_.load(std::memory_order_acquire) != due) {  // the next was due before this ended
      overruns_.store(overruns_.load(std::memory_order_relaxed) + 1u, std::memory_order_relaxed);
    }
    return true;
  }

  std::uint32_t boundaries() const noexcept { return boundaries_.load(std::memory_order_relaxed); }
  std::uint32_t periods() const noexcept { return periods_.load(std::memory_order_relaxed); }
  /// Periods that ended after the next boundary had passed.
  std::uint32_t overruns() const noexcept { return overruns_.load(std::memory_order_relaxed); }
  /// Boundaries that got no period of their own (skipped after an overrun).
  std::uint32_t skipped() const noexcept { return skipped_.load(std::memory_order_relaxed); }

 private:
  SharedWord<std::uint32_t> boundaries_{0};  // written by the timer interrupt
  std::uint32_t started_ = 0;                // period context only
  SharedWord<std::uint32_t> periods_{0};
  SharedWord<std::uint32_t> overruns_{0};
  SharedWord<std::uint32_t> skipped_{0};
};

}  // namespace quadfx::app
