// The receive ring of the UART drivers: the UART's interrupt push()es each byte, the thread
// read()s them; it counts the link's frame delimiters (0x00) so the thread can sleep until a
// whole frame arrived. Single producer (the interrupt), single consumer (the thread), no
// lock: the indices are single words each side alone writes. No heap.
#pragma once

#include <cstddef>
#include <cstdint>

namespace quadfx::drivers {

class RxRing {
 public:
  static constexpr std::uint32_t kSize = 1024;  // power of two

  /// Interrupt: one received byte (dropped and counted when the ring is full).
  void push(std::uint8_t byte) noexcept {
    const std::uint32_t h = head_;
    if (h - tail_ >= kSize) {
      ++overflows_;
      return;
    }
    bytes_[h & (kSize - 1)] = byte;
    head_ = h + 1;
    if (byte == 0x00u) delimiters_ = delimiters_ + 1;
  }
  /// Thread: up to `capacity` bytes; returns the count.
  std::size_t read(std::uint8_t* out, std::size_t capacity) noexcept {
    std::size_t n = 0;
    std::uint32_t t = tail_;
    const std::uint32_t h = head_;
    const std::uint32_t d = delimiters_;  // read before the bytes: never ahead of them
    while (n < capacity && t != h) out[n++] = bytes_[t++ & (kSize - 1)];
    tail_ = t;
    if (t == h) delimiters_seen_ = d;
    return n;
  }
  bool empty() const noexcept { return head_ == tail_; }
  /// A 0x00 arrived since the last read() emptied the ring, or it is half full.
  bool frame_ready() const noexcept { return delimiters_ != delimiters_seen_ || head_ - tail_ >= kSize / 2; }
  std::uint32_t overflows() const noexcept { return overflows_; }

 private:
  std::uint8_t bytes_[kSize]{};
  volatile std::uint32_t head_ = 0;        // the interrupt
  volatile std::uint32_t tail_ = 0;        // the thread
  volatile std::uint32_t delimiters_ = 0;  // 0x00 bytes received (the interrupt)
  std::uint32_t delimiters_seen_ = 0;      // ... when the thread last emptied the ring
  std::uint32_t overflows_ = 0;
};

}  // namespace quadfx::drivers
