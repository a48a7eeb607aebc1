// Transmission out of the period's context: the period queues its frames here (push, never
// blocks: a frame that does not fit whole is dropped and counted, the receiver sees a sequence
// gap), and the thread (or a low-priority interrupt) drains the ring to the UART. Single
// producer, single consumer, lock free; capacity a power of two.
//
//   ControlLoop loop(controller, robot, &TxRing<N>::tx, &ring);   // TxFn: the period's context
//   for (;;) { while (ring.pop(byte)) uart.write(byte); ... }    // thread
#pragma once

#include <cstddef>
#include <cstdint>

#include "quadfx/app/shared_word.hpp"

namespace quadfx::app {

template <std::size_t N>
class TxRing {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "TxRing capacity: a power of two");

 public:
  /// Producer: all of data or nothing (a frame is never sent in part). False: dropped.
  bool push(const std::uint8_t* data, std::size_t size) noexcept {
    const std::uint32_t head = head_.load(std::memory_order_relaxed);
    const std::uint32_t tail = tail_.load(std::memory_order_acquire);
    if (size > N - (head - tail)) {
      dropped_.store(dropped_.load(std::memory_order_relaxed) + 1u, std::memory_order_relaxed);
      return false;
    }
    for (std::size_t i = 0; i < size; ++i) bytes_[(head + i) & (N - 1)] = data[i];
    head_.store(head + static_cast<std::uint32_t>(size), std::memory_order_release);
    return true;
  }
  /// A TxFn (control_loop.hpp) pushing into the ring `ctx`.
  static void tx(void* ctx, const std::uint8_t* data, std::size_t size) noexcept {
    static_cast<TxRing*>(ctx)->push(data, size);
  }

  /// Consumer: the oldest byte, if any.
  bool pop(std::uint8_t& byte) noexcept {
    const std::uint32_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    byte = bytes_[tail & (N - 1)];
    tail_.store(tail + 1u, std::memory_order_release);
    return true;
  }
  bool empty() const noexcept {
    return tail_.load(std::memory_order_acquire) == head_.load(std::memory_order_acquire);
  }
  /// Frames dropped because the ring was full.
  std::uint32_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

 private:
  std::uint8_t bytes_[N]{};
  SharedWord<std::uint32_t> head_{0};  // producer
  SharedWord<std::uint32_t> tail_{0};  // consumer
  SharedWord<std::uint32_t> dropped_{0};
};

}  // namespace quadfx::app
