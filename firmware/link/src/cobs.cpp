#include "quadfx/link/cobs.hpp"

namespace quadfx::link {

std::size_t cobs_encode(const std::uint8_t* in, std::size_t size, std::uint8_t* out,
                        std::size_t capacity) noexcept {
  // One pass, one branch per byte: the payloads are float-heavy with many zero bytes (0.0f,
  // small integers), where per-block setup would cost more than it saves.
  if (capacity < cobs_max_encoded_size(size)) return 0;
  std::size_t code_at = 0;  // where the current block's code byte goes
  std::size_t w = 1;
  std::uint8_t code = 1;
  for (std::size_t i = 0; i < size; ++i) {
    if (in[i] == 0x00u) {
      out[code_at] = code;
      code_at = w++;
      code = 1;
      continue;
    }
    out[w++] = in[i];
    if (++code == 0xFFu) {
      out[code_at] = code;
      code_at = w++;
      code = 1;
    }
  }
  out[code_at] = code;
  return w;
}

long cobs_decode(const std::uint8_t* in, std::size_t size, std::uint8_t* out,
                 std::size_t capacity) noexcept {
  std::size_t r = 0;
  std::size_t w = 0;
  while (r < size) {
    const std::uint8_t code = in[r++];
    if (code == 0x00u) return -1;
    for (std::uint8_t k = 1; k < code; ++k) {
      if (r >= size || in[r] == 0x00u || w >= capacity) return -1;
      out[w++] = in[r++];
    }
    if (code != 0xFFu && r < size) {
      if (w >= capacity) return -1;
      out[w++] = 0x00u;
    }
  }
  return static_cast<long>(w);
}

}  // namespace quadfx::link
