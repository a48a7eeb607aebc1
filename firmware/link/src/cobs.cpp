#include "quadfx/link/cobs.hpp"

#include <array>
#include <cstring>

#include "quadfx/link/words.hpp"

#if defined(__ARM_FEATURE_MVE) && !defined(QUADFX_LINK_NO_MVE)
#include <arm_mve.h>
#define QUADFX_COBS_MVE 1
#else
#define QUADFX_COBS_MVE 0
#endif

namespace quadfx::link {

namespace {

/// What a word with zero bytes does to the output, by its pattern of zero bytes (bit k set:
/// byte k is zero): `patch` holds, in every zero byte but the last, the code of the block
/// that zero starts (the distance to the next zero); `first` is where the first zero is
/// (it closes the current block), `last` where the last is (the new open block's code byte).
struct ZeroPattern {
  std::uint32_t patch;
  std::uint8_t first;
  std::uint8_t last;
};

constexpr std::array<ZeroPattern, 16> make_zero_patterns() noexcept {
  std::array<ZeroPattern, 16> t{};
  for (unsigned p = 1; p < 16; ++p) {
    unsigned prev = 4;
    for (unsigned k = 0; k < 4; ++k) {
      if (!(p & (1u << k))) continue;
      if (prev == 4) t[p].first = static_cast<std::uint8_t>(k);
      else t[p].patch |= (k - prev) << (8 * prev);
      prev = k;
    }
    t[p].last = static_cast<std::uint8_t>(prev);
  }
  return t;
}
constexpr std::array<ZeroPattern, 16> kZeroPatterns = make_zero_patterns();

/// The 4-bit zero-byte pattern of a zero_byte_mask(): bits 7, 15, 23, 31 gathered into 0..3
/// by one multiply (the shifted copies land on distinct bits, no carries).
inline unsigned zero_pattern_index(std::uint32_t mask) noexcept {
  return ((mask >> 7) * 0x10204080u) >> 28;
}

}  // namespace

std::size_t cobs_encode(const std::uint8_t* in, std::size_t size, std::uint8_t* out,
                        std::size_t capacity) noexcept {
  // Word at a time. As long as no block reaches 254 bytes, COBS(in) is the code byte of the
  // first block followed by `in` itself with every zero byte replaced by the code of the block
  // it starts. So four input bytes are copied with one load and one store, and only the zero
  // bytes among them (zero_byte_mask finds them all at once) are patched: each closes the
  // current block, whose code is now known, and is itself the next block's code byte, written
  // when that block closes. A word of four zeros (frequent: counters, 0.0f) is four one-byte
  // blocks. Where a block could reach 254 bytes without a zero within the next word, the
  // bytes go one at a time, which inserts the full 0xFF blocks. With MVE (Cortex-M55) 16 bytes
  // are checked at once (below), the same bytes.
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
    // Zeros move code_at up, which only raises this bound, so it is not recomputed in the
    // loop (a stale bound hands over to the byte step early, at most once per ~250 bytes).
    const Index last = word_limit(code_at);
    if (i <= last) {
      const std::uint8_t* p = in + i;
      const std::uint8_t* const p_last = in + last;
      std::uint8_t* q = o + i;
      std::uint8_t* code_p = out + code_at;
      // One word: copied, its zero bytes patched; returns where the open block's code goes.
      auto word = [](const std::uint8_t* wp, std::uint8_t* wq, std::uint8_t* wcode) noexcept {
        const std::uint32_t v = detail::load_le32(wp);
        std::memcpy(wq, wp, 4);  // the zero bytes are overwritten by codes later
        if (v == 0u) {
          *wcode = static_cast<std::uint8_t>(wq - wcode);
          detail::store_le32(wq, 0x01010101u);  // three empty blocks; the 4th code is open
          return wq + 3;
        }
        std::uint32_t m = detail::zero_byte_mask(v);
        if (m == 0u) return wcode;  // four data bytes
        // Keeps GCC from computing the pattern lookup ahead of the branch, on every word.
        __asm__ volatile("" : "+r"(m));
        const ZeroPattern& z = kZeroPatterns[zero_pattern_index(m)];
        detail::store_le32(wq, v | z.patch);
        *wcode = static_cast<std::uint8_t>(wq + z.first - wcode);
        return wq + z.last;
      };
#if QUADFX_COBS_MVE
      // 16 bytes at a time while all four words are inside the bound: copied by one vector, and
      // done when none of them is zero (one VCMP); sixteen zeros are sixteen one-byte blocks
      // (the current block closed, fifteen codes 1, the last code open); otherwise word by word.
      const uint8x16_t ones = vdupq_n_u8(1);
      for (; p_last - p >= 12; p += 16, q += 16) {
        const uint8x16_t v = vld1q_u8(p);
        vst1q_u8(q, v);
        const mve_pred16_t zero = vcmpeqq_n_u8(v, 0);
        if (zero == 0) continue;
        if (zero == 0xFFFFu) {
          *code_p = static_cast<std::uint8_t>(q - code_p);
          vst1q_u8(q, ones);
          code_p = q + 15;
          continue;
        }
        code_p = word(p, q, code_p);
        code_p = word(p + 4, q + 4, code_p);
        code_p = word(p + 8, q + 8, code_p);
        code_p = word(p + 12, q + 12, code_p);
      }
#endif
      for (; p <= p_last; p += 4, q += 4) code_p = word(p, q, code_p);
      i = p - in;
      code_at = code_p - out;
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
