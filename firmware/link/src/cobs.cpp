#include "quadfx/link/cobs.hpp"

#include <cstring>

#include "quadfx/link/words.hpp"

namespace quadfx::link {

std::size_t cobs_encode(const std::uint8_t* in, std::size_t size, std::uint8_t* out,
                        std::size_t capacity) noexcept {
  // Word at a time. As long as no block reaches 254 bytes, COBS(in) is the code byte of the
  // first block followed by `in` itself with every zero byte replaced by the code of the block
  // it starts. So four input bytes are copied with one load and one store, and only the zero
  // bytes among them (zero_byte_mask finds them all at once) are patched: each closes the
  // current block, whose code is now known, and is itself the next block's code byte, written
  // when that block closes. A word of four zeros (frequent: counters, 0.0f) is four one-byte
  // blocks. Where a block could reach 254 bytes without a zero within the next word, the
  // bytes go one at a time, which inserts the full 0xFF blocks.
  // Invariant: the current block's code is w - code_at (its bytes + 1). In the word loop
  // input and output move together, so out index = i + d with d = w - i fixed, and both
  // word conditions fold into one bound on i (`last`).
  if (capacity < cobs_max_encoded_size(size)) return 0;
  using Index = std::ptrdiff_t;
  const Index n = static_cast<Index>(size);
  Index code_at = 0;  // where the current block's code byte goes
  Index w = 1;        // next output byte
  Index i = 0;        // next input byte
  for (;;) {
    const Index d = w - i;
    std::uint8_t* const o = out + d;  // o[i] is where in[i] goes
    // Last i that starts a word: 4 input bytes left and the code after the word <= 0xFE.
    auto word_limit = [n, d](Index code) noexcept {
      const Index by_code = code + (0xFE - 4) - d;
      return by_code < n - 4 ? by_code : n - 4;
    };
    Index last = word_limit(code_at);
    while (i <= last) {
      const std::uint32_t v = detail::load_le32(in + i);
      std::memcpy(o + i, in + i, 4);  // the zero bytes are overwritten by codes later
      if (v == 0u) {
        out[code_at] = static_cast<std::uint8_t>(i + d - code_at);
        const std::uint32_t ones = 0x01010101u;  // three empty blocks; the 4th code is open
        std::memcpy(o + i, &ones, 4);
        code_at = i + d + 3;
        last = word_limit(code_at);
      } else if (std::uint32_t m = detail::zero_byte_mask(v); m != 0u) {
        do {
          const Index at = i + d + static_cast<Index>(detail::lowest_byte_index(m));
          out[code_at] = static_cast<std::uint8_t>(at - code_at);
          code_at = at;
          m &= m - 1u;
        } while (m != 0u);
        last = word_limit(code_at);
      }
      i += 4;
    }
    w = i + d;
    if (i >= n) break;
    // One byte.
    const std::uint8_t b = in[i++];
    if (b == 0x00u) {
      out[code_at] = static_cast<std::uint8_t>(w - code_at);
      code_at = w++;
      continue;
    }
    out[w++] = b;
    if (w - code_at == 0xFF) {  // 254 bytes without a zero: a full block, no implied zero
      out[code_at] = 0xFFu;
      code_at = w++;
    }
  }
  out[code_at] = static_cast<std::uint8_t>(w - code_at);
  return static_cast<std::size_t>(w);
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
