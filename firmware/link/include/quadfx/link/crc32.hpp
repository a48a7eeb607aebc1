// CRC-32 of the link frames: the IEEE 802.3 / zlib polynomial, reflected.
//
//   width 32, poly 0x04C11DB7 (reflected 0xEDB88320), init 0xFFFFFFFF, refin/refout true,
//   xorout 0xFFFFFFFF; check value of "123456789" is 0xCBF43926.
//
// Table driven, slicing by 4 (four 256-entry tables, 4 KiB of flash, built at compile time).
// At run time the bytes before the first 4-byte boundary go one at a time, then whole aligned
// words (one 32-bit load each instead of four byte loads and three ORs), eight bytes per loop
// turn, then the tail: about 3.4 instructions per byte on a Cortex-M4 (6.3 with the
// byte-assembled words, about 9 with one table). In constant evaluation (static_assert) the
// same tables are used byte-assembled. CRC-32 keeps a Hamming distance of 5 up to 2974 bits,
// longer than every quadfx frame, so any 1..4 bit errors inside a frame are always detected.
// On Armv8.1-M with MVE (Cortex-M55) 16 bytes go at a time, slicing by 16 (16 tables, 16 KiB):
// the 16 table indices in four vectors (VLDRB.U32 of 4 bytes each, the register's bytes XORed
// into the first four), four word gathers, the XOR of their lanes: about 1.6 instructions per
// byte; the rest of the buffer by the word path. The same CRC (each step is the table
// definition's own XOR of lookups); QUADFX_LINK_NO_MVE keeps the word path.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "quadfx/link/words.hpp"

#if defined(__ARM_FEATURE_MVE) && !defined(QUADFX_LINK_NO_MVE)
#include <arm_mve.h>
#define QUADFX_CRC32_MVE 1
#else
#define QUADFX_CRC32_MVE 0
#endif

namespace quadfx::link {

namespace detail {
constexpr std::array<std::uint32_t, 256> make_crc32_table() noexcept {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256u; ++i) {
    std::uint32_t c = i;
    for (int bit = 0; bit < 8; ++bit) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
    table[i] = c;
  }
  return table;
}
inline constexpr std::array<std::uint32_t, 256> kCrc32Table = make_crc32_table();

/// kSlice[k][i]: CRC register contribution of byte i followed by k zero bytes.
constexpr std::array<std::array<std::uint32_t, 256>, 4> make_slice_tables() noexcept {
  std::array<std::array<std::uint32_t, 256>, 4> t{};
  t[0] = make_crc32_table();
  for (int k = 1; k < 4; ++k)
    for (std::uint32_t i = 0; i < 256u; ++i)
      t[static_cast<unsigned>(k)][i] =
          (t[static_cast<unsigned>(k - 1)][i] >> 8) ^ t[0][t[static_cast<unsigned>(k - 1)][i] & 0xFFu];
  return t;
}
inline constexpr std::array<std::array<std::uint32_t, 256>, 4> kCrc32Slice = make_slice_tables();
}  // namespace detail

inline constexpr std::uint32_t kCrc32Init = 0xFFFFFFFFu;

namespace detail {
/// One slicing-by-4 step: the register after four more bytes, `reg` already XORed with them
/// (little-endian: the first byte in the low 8 bits).
constexpr std::uint32_t crc32_slice4(std::uint32_t reg) noexcept {
  const auto& t = kCrc32Slice;
  return t[3][reg & 0xFFu] ^ t[2][(reg >> 8) & 0xFFu] ^ t[1][(reg >> 16) & 0xFFu] ^ t[0][reg >> 24];
}

constexpr std::uint32_t crc32_byte(std::uint32_t reg, std::uint8_t b) noexcept {
  return kCrc32Slice[0][(reg ^ b) & 0xFFu] ^ (reg >> 8);
}

/// The four bytes at `p`, 4-byte aligned, as a little-endian word (one LDR).
inline std::uint32_t load_aligned_le32(const std::uint8_t* p) noexcept {
  return load_le32(static_cast<const std::uint8_t*>(__builtin_assume_aligned(p, 4)));
}

#if QUADFX_CRC32_MVE
/// kCrc32Slice16[256 k + i]: CRC register contribution of byte i followed by k zero bytes,
/// k in [0, 16).
constexpr std::array<std::uint32_t, 16 * 256> make_slice16_tables() noexcept {
  std::array<std::uint32_t, 16 * 256> t{};
  const std::array<std::uint32_t, 256> t0 = make_crc32_table();
  for (std::uint32_t i = 0; i < 256u; ++i) t[i] = t0[i];
  for (std::uint32_t k = 1; k < 16u; ++k)
    for (std::uint32_t i = 0; i < 256u; ++i) {
      const std::uint32_t prev = t[256u * (k - 1u) + i];
      t[256u * k + i] = (prev >> 8) ^ t0[prev & 0xFFu];
    }
  return t;
}
inline constexpr std::array<std::uint32_t, 16 * 256> kCrc32Slice16 = make_slice16_tables();

/// The register after 16 more bytes at `p` (any alignment): byte b (0..15) looked up in table
/// 15 - b, the register's byte j XORed into byte j's index first (the register's bytes as
/// lanes by one VLDRB.U32 from memory). Lane j of each index vector reads table 3 - j from the
/// vector's base (`t + 1024 * (12 - 4g)` words for bytes 4g .. 4g + 3): `lane_tables`.
inline std::uint32_t crc32_block16_mve(std::uint32_t reg, const std::uint8_t* p, uint32x4_t lane_tables) noexcept {
  const std::uint32_t* t = kCrc32Slice16.data();
  alignas(4) std::uint8_t reg_le[4];
  store_le32(reg_le, reg);
  const uint32x4_t i0 = veorq_u32(vldrbq_u32(p), vldrbq_u32(reg_le));
  uint32x4_t acc = vldrwq_gather_shifted_offset_u32(t + 12 * 256, vaddq_u32(i0, lane_tables));
  acc = veorq_u32(acc, vldrwq_gather_shifted_offset_u32(t + 8 * 256, vaddq_u32(vldrbq_u32(p + 4), lane_tables)));
  acc = veorq_u32(acc, vldrwq_gather_shifted_offset_u32(t + 4 * 256, vaddq_u32(vldrbq_u32(p + 8), lane_tables)));
  acc = veorq_u32(acc, vldrwq_gather_shifted_offset_u32(t, vaddq_u32(vldrbq_u32(p + 12), lane_tables)));
  return (vgetq_lane_u32(acc, 0) ^ vgetq_lane_u32(acc, 2)) ^ (vgetq_lane_u32(acc, 1) ^ vgetq_lane_u32(acc, 3));
}
#endif

/// Run-time path: unaligned head byte by byte, aligned words, tail byte by byte.
inline std::uint32_t crc32_update_words(std::uint32_t reg, const std::uint8_t* data,
                                        std::size_t size) noexcept {
  while (size != 0 && (reinterpret_cast<std::uintptr_t>(data) & 3u) != 0) {
    reg = crc32_byte(reg, *data++);
    --size;
  }
  // One base register per table: a lookup is then an extract and a load with a shifted index.
  // (The tables are contiguous, and GCC folds the four bases into one base plus offsets,
  // which costs Thumb-2 an extra ADD per byte; the empty asm hides that they are related.)
  const std::uint32_t* t0 = kCrc32Slice[0].data();
  const std::uint32_t* t1 = kCrc32Slice[1].data();
  const std::uint32_t* t2 = kCrc32Slice[2].data();
  const std::uint32_t* t3 = kCrc32Slice[3].data();
  __asm__("" : "+r"(t1), "+r"(t2), "+r"(t3));
  auto slice4 = [t0, t1, t2, t3](std::uint32_t r) noexcept {
    return t3[r & 0xFFu] ^ t2[(r >> 8) & 0xFFu] ^ t1[(r >> 16) & 0xFFu] ^ t0[r >> 24];
  };
  for (; size >= 8; size -= 8, data += 8) {
    reg = slice4(reg ^ load_aligned_le32(data));
    reg = slice4(reg ^ load_aligned_le32(data + 4));
  }
  if (size >= 4) {
    reg = slice4(reg ^ load_aligned_le32(data));
    size -= 4;
    data += 4;
  }
  for (; size != 0; --size) reg = crc32_byte(reg, *data++);
  return reg;
}
}  // namespace detail

/// Feeds bytes into a running (not yet finalised) CRC register. Any alignment and length.
constexpr std::uint32_t crc32_update(std::uint32_t reg, const std::uint8_t* data,
                                     std::size_t size) noexcept {
  if (!__builtin_is_constant_evaluated()) {
#if QUADFX_CRC32_MVE
    if (size >= 16) {
      // Lane j: table 3 - j from the vector's base.
      const uint32x4_t lane_tables = vsubq_u32(vdupq_n_u32(3u * 256u), vmulq_n_u32(vidupq_n_u32(0u, 1), 256u));
      for (; size >= 16; size -= 16, data += 16) reg = detail::crc32_block16_mve(reg, data, lane_tables);
    }
#endif
    return detail::crc32_update_words(reg, data, size);
  }
  std::size_t i = 0;
  for (; i + 4 <= size; i += 4) {
    reg = detail::crc32_slice4(
        reg ^ (static_cast<std::uint32_t>(data[i]) | (static_cast<std::uint32_t>(data[i + 1]) << 8) |
               (static_cast<std::uint32_t>(data[i + 2]) << 16) |
               (static_cast<std::uint32_t>(data[i + 3]) << 24)));
  }
  for (; i < size; ++i) reg = detail::crc32_byte(reg, data[i]);
  return reg;
}

constexpr std::uint32_t crc32_final(std::uint32_t reg) noexcept { return reg ^ 0xFFFFFFFFu; }

/// CRC-32 of a whole buffer.
constexpr std::uint32_t crc32(const std::uint8_t* data, std::size_t size) noexcept {
  return crc32_final(crc32_update(kCrc32Init, data, size));
}

}  // namespace quadfx::link
