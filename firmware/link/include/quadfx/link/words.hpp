// Word-at-a-time helpers of the link's byte loops (CRC, COBS): 32-bit loads in little-endian
// order and the exact zero-byte mask. Portable C++; on the little-endian targets (x86, ARM)
// a load is a single instruction (unaligned loads are allowed on ARMv7-M and x86).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace quadfx::link::detail {

/// The four bytes at `p` (any alignment) as a little-endian word: p[0] in bits 0..7.
inline std::uint32_t load_le32(const std::uint8_t* p) noexcept {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  std::uint32_t v;
  std::memcpy(&v, p, sizeof v);
  return v;
#else
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
#endif
}

/// Bit 7 of byte k of the result is set exactly when byte k of `v` is zero; every other bit
/// is clear. (b & 0x7F) + 0x7F sets bit 7 when the low seven bits are not all zero and never
/// carries into the next byte; OR-ing b adds its bit 7. Unlike the shorter
/// (v - 0x01010101) & ~v & 0x80808080, it has no false positives above a zero byte.
constexpr std::uint32_t zero_byte_mask(std::uint32_t v) noexcept {
  return ~(((v & 0x7F7F7F7Fu) + 0x7F7F7F7Fu) | v) & 0x80808080u;
}

/// Stores `v` at `p` (any alignment) in little-endian order.
inline void store_le32(std::uint8_t* p, std::uint32_t v) noexcept {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  std::memcpy(p, &v, sizeof v);
#else
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
#endif
}

}  // namespace quadfx::link::detail
