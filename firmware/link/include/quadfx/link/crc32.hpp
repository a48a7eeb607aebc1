// CRC-32 of the link frames: the IEEE 802.3 / zlib polynomial, reflected.
//
//   width 32, poly 0x04C11DB7 (reflected 0xEDB88320), init 0xFFFFFFFF, refin/refout true,
//   xorout 0xFFFFFFFF; check value of "123456789" is 0xCBF43926.
//
// Table driven, one 256-entry table (1 KiB of flash) built at compile time. CRC-32 keeps a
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
}  // namespace detail

inline constexpr std::uint32_t kCrc32Init = 0xFFFFFFFFu;

/// Feeds bytes into a running (not yet finalised) CRC register.
constexpr std::uint32_t crc32_update(std::uint32_t reg, const std::uint8_t* data,
                                     std::size_t size) noexcept {
  for (std::size_t i = 0; i < size; ++i)
    reg = detail::kCrc32Table[(reg ^ data[i]) & 0xFFu] ^ (reg >> 8);
  return reg;
}

constexpr std::uint32_t crc32_final(std::uint32_t reg) noexcept { return reg ^ 0xFFFFFFFFu; }

/// CRC-32 of a whole buffer.
constexpr std::uint32_t crc32(const std::uint8_t* data, std::size_t size) noexcept {
  return crc32_final(crc32_update(kCrc32Init, data, size));
}

}  // namespace quadfx::link
