// CRC-32 of the link frames: the IEEE 802.3 / zlib polynomial, reflected.
//
//   width 32, poly 0x04C11DB7 (reflected 0xEDB88320), init 0xFFFFFFFF, refin/refout true,
//   xorout 0xFFFFFFFF; check value of "123456789" is 0xCBF43926.
//
// Table driven, slicing by 4 (four 256-entry tables, 4 KiB of flash, built at compile time):
// about 2.5 instructions per byte on a Cortex-M4 instead of about 6 with one table. CRC-32 keeps a
// Hamming distance of 5 up to 2974 bits, longer than every quadfx frame, so any 1..4 bit
// errors inside a frame are always detected.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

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

/// Feeds bytes into a running (not yet finalised) CRC register.
constexpr std::uint32_t crc32_update(std::uint32_t reg, const std::uint8_t* data,
                                     std::size_t size) noexcept {
  const auto& t = detail::kCrc32Slice;
  std::size_t i = 0;
  for (; i + 4 <= size; i += 4) {
    reg ^= static_cast<std::uint32_t>(data[i]) | (static_cast<std::uint32_t>(data[i + 1]) << 8) |
           (static_cast<std::uint32_t>(data[i + 2]) << 16) | (static_cast<std::uint32_t>(data[i + 3]) << 24);
    reg = t[3][reg & 0xFFu] ^ t[2][(reg >> 8) & 0xFFu] ^ t[1][(reg >> 16) & 0xFFu] ^ t[0][reg >> 24];
  }
  for (; i < size; ++i) reg = t[0][(reg ^ data[i]) & 0xFFu] ^ (reg >> 8);
  return reg;
}

constexpr std::uint32_t crc32_final(std::uint32_t reg) noexcept { return reg ^ 0xFFFFFFFFu; }

/// CRC-32 of a whole buffer.
constexpr std::uint32_t crc32(const std::uint8_t* data, std::size_t size) noexcept {
  return crc32_final(crc32_update(kCrc32Init, data, size));
}

}  // namespace quadfx::link
