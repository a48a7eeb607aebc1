// A word two contexts share (an interrupt and the code it preempts): std::atomic, and
// copyable for the one case that copies a loop, in the thread context with both quiet (the
// trainer's look-ahead copies the whole ControlLoop). Lock free for the sizes used here (1, 2
// and 4 bytes: LDREX / STREX on Cortex-M3/M4/M7).
#pragma once

#include <atomic>

namespace quadfx::app {

template <class T>
class SharedWord : public std::atomic<T> {
 public:
  static_assert(std::atomic<T>::is_always_lock_free, "a word shared with an interrupt must be lock free");
  using std::atomic<T>::operator=;
  constexpr SharedWord(T v = T{}) noexcept : std::atomic<T>(v) {}  // NOLINT: implicit like std::atomic
  SharedWord(const SharedWord& o) noexcept : std::atomic<T>(o.load(std::memory_order_relaxed)) {}
  SharedWord& operator=(const SharedWord& o) noexcept {
    this->store(o.load(std::memory_order_relaxed), std::memory_order_relaxed);
    return *this;
  }
};

}  // namespace quadfx::app
