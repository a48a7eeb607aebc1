// Consistent Overhead Byte Stuffing (Cheshire & Baker, 1999): a framing that removes every
// 0x00 from the payload so that 0x00 can delimit frames.
//
// Encoding: the payload is cut at each zero into blocks; each block is sent as a code byte
// n = (block length + 1) followed by the block's n - 1 non-zero bytes, the zero itself being
// implied. A block of 254 non-zero bytes is sent with code 0xFF and no implied zero. The
// overhead is at most 1 byte per 254 bytes (+1): cobs_max_encoded_size().
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "quadfx/link/words.hpp"

#if defined(__ARM_FEATURE_MVE) && !defined(QUADFX_LINK_NO_MVE)
#include <arm_mve.h>
#define QUADFX_COBS_DECODE_MVE 1
#else
#define QUADFX_COBS_DECODE_MVE 0
#endif

namespace quadfx::link {

constexpr std::size_t cobs_max_encoded_size(std::size_t payload_size) noexcept {
  return payload_size + payload_size / 254u + 1u;
}

/// Encodes `size` bytes of `in` into `out` (no delimiter). Returns the encoded length, or 0
/// when `capacity` is too small (out is then unspecified).
std::size_t cobs_encode(const std::uint8_t* in, std::size_t size, std::uint8_t* out,
                        std::size_t capacity) noexcept;

/// Decodes one whole COBS block sequence (without delimiter). Returns the decoded length, or
/// -1 when the input holds a 0x00, ends inside a block, or does not fit in `capacity`.
long cobs_decode(const std::uint8_t* in, std::size_t size, std::uint8_t* out,
                 std::size_t capacity) noexcept;

/// Streaming decoder: push the received bytes one at a time; a 0x00 ends a frame.
/// `Capacity` bounds the decoded frame; a longer frame is dropped up to its delimiter.
template <std::size_t Capacity>
class CobsStreamDecoder {
 public:
  enum class Event : std::uint8_t {
    None,       // byte consumed, frame not complete
    Frame,      // a complete frame is in data()/size()
    Empty,      // a delimiter with no data (idle line, or back-to-back delimiters)
    Truncated,  // a delimiter arrived inside a block: the frame lost bytes
    Overflow,   // the frame was longer than Capacity; dropped at its delimiter
  };

  Event push(std::uint8_t byte) noexcept {
    if (byte == 0x00u) {
      Event ev = Event::Frame;
      if (overflow_) ev = Event::Overflow;
      else if (remaining_ != 0) ev = Event::Truncated;
      else if (!started_) ev = Event::Empty;
      frame_size_ = (ev == Event::Frame) ? size_ : 0;
      size_ = 0;
      remaining_ = 0;
      code_ = 0xFFu;
      started_ = false;
      overflow_ = false;
      return ev;
    }
    if (overflow_) return Event::None;
    if (remaining_ == 0) {
      // A code byte. The previous block (unless it was a full 0xFF block) implies a zero.
      if (started_ && code_ != 0xFFu) emit(0x00u);
      started_ = true;
      code_ = byte;
      remaining_ = static_cast<std::uint8_t>(byte - 1u);
    } else {
      emit(byte);
      --remaining_;
    }
    return Event::None;
  }

  /// Consumes bytes of `data` up to and including the first delimiter that ends a non-empty
  /// frame (or all of them); returns how many were consumed and, in `ev`, the event of the last
  /// one (None when no such delimiter). Same frames and errors as push() byte by byte, with
  /// the state kept in registers; empty frames (push(): Event::Empty) are skipped silently.
  ///
  /// Inside a frame the output is the input shifted by one with each code byte replaced by
  /// the zero it implies (a code after a full 0xFF block implies none). So while four input
  /// bytes hold no delimiter and fit, they are copied with one load and one store, and the
  /// code bytes among them (found by following the block lengths) become zeros in place.
  /// The first code byte, the bytes next to a delimiter, a code after a 0xFF block and the
  /// last bytes before Capacity go one at a time. With MVE (Cortex-M55) 16 bytes of one block
  /// without a delimiter are copied at once.
  std::size_t feed(const std::uint8_t* data, std::size_t n, Event& ev) noexcept {
    std::size_t size = size_;
    std::uint8_t remaining = remaining_;  // data bytes left in the block; then a code byte
    std::uint8_t code = code_;
    bool started = started_;
    bool overflow = overflow_;
    std::size_t i = 0;
    ev = Event::None;
    while (i < n) {
      if (started && !overflow) {
        // Input and output advance together here: one bound for both.
        std::size_t words = (n - i) / 4;
        if (words > (Capacity - size) / 4) words = (Capacity - size) / 4;
        const std::uint8_t* src = data + i;
        std::uint8_t* dst = buffer_ + size;  // beyond size: scratch until committed
        std::size_t rem = remaining;         // natural width: no narrowing in the loop
        unsigned c = code;
#if QUADFX_COBS_DECODE_MVE
        // 16 data bytes at a time while the block has them (no code byte among them) and no
        // delimiter is among them (one VCMP): one vector copy.
        for (; words >= 4 && rem >= 16; words -= 4, rem -= 16, src += 16, dst += 16) {
          const uint8x16_t v = vld1q_u8(src);
          if (vcmpeqq_n_u8(v, 0) != 0) break;  // the word loop finds the delimiter
          vst1q_u8(dst, v);
        }
#endif
        for (; words != 0; --words, src += 4, dst += 4) {
          if (detail::zero_byte_mask(detail::load_le32(src)) != 0) break;  // a delimiter
          std::memcpy(dst, src, 4);
          if (rem >= 4) {
            rem -= 4;
            continue;
          }
          std::size_t k = rem;  // offset of the next code byte in this word
          unsigned c_word = c;
          while (k < 4 && c_word != 0xFFu) {
            c_word = src[k];
            dst[k] = 0x00u;
            k += c_word;  // >= 1: no zero in the word
          }
          if (k < 4) break;  // a code after a 0xFF block: no zero, the bytes shift
          c = c_word;
          rem = k - 4;
        }
        // Commit the whole words (a word left by `break` is redone byte by byte).
        const std::size_t done = static_cast<std::size_t>(src - (data + i));
        i += done;
        size += done;
        remaining = static_cast<std::uint8_t>(rem);
        code = static_cast<std::uint8_t>(c);
      }
      if (i >= n) break;
      const std::uint8_t byte = data[i++];
      if (byte == 0x00u) {
        if (!started) {  // an empty frame (idle line, back-to-back delimiters): nothing to report
          frame_size_ = 0;
          continue;
        }
        size_ = size;
        remaining_ = remaining;
        code_ = code;
        started_ = started;
        overflow_ = overflow;
        ev = push(0x00u);
        return i;
      }
      if (overflow) continue;
      if (remaining == 0) {
        if (started && code != 0xFFu) {
          if (size >= Capacity) {
            overflow = true;
            continue;
          }
          buffer_[size++] = 0x00u;
        }
        started = true;
        code = byte;
        remaining = static_cast<std::uint8_t>(byte - 1u);
      } else {
        if (size >= Capacity) {
          overflow = true;
          continue;
        }
        buffer_[size++] = byte;
        --remaining;
      }
    }
    size_ = size;
    remaining_ = remaining;
    code_ = code;
    started_ = started;
    overflow_ = overflow;
    return i;
  }

  /// The last complete frame (valid until the next push that completes or starts a frame).
  const std::uint8_t* data() const noexcept { return buffer_; }
  std::size_t size() const noexcept { return frame_size_; }
  static constexpr std::size_t capacity() noexcept { return Capacity; }

  void reset() noexcept {
    size_ = 0;
    frame_size_ = 0;
    remaining_ = 0;
    code_ = 0xFFu;
    started_ = false;
    overflow_ = false;
  }

 private:
  void emit(std::uint8_t b) noexcept {
    if (size_ >= Capacity) {
      overflow_ = true;
      return;
    }
    buffer_[size_++] = b;
  }

  alignas(4) std::uint8_t buffer_[Capacity]{};  // aligned: the CRC reads it in words
  std::size_t size_ = 0;
  std::size_t frame_size_ = 0;
  std::uint8_t remaining_ = 0;
  std::uint8_t code_ = 0xFFu;
  bool started_ = false;
  bool overflow_ = false;
};

}  // namespace quadfx::link
