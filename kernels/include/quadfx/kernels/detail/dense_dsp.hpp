// Cortex-M DSP-extension path of Dense::forward (included by dense.hpp; do not include alone).
// Same exact integer sums as forward_portable(), so the outputs are bit-identical.
#pragma once

#if QUADFX_KERNELS_DSP

namespace quadfx::kern {
namespace detail {

/// SXTB16 of x rotated right by 8: sign-extended bytes 1 and 3 as two halfwords.
inline std::uint32_t sxtb16_ror8(std::uint32_t x) noexcept {
  std::uint32_t r;
  __asm__("sxtb16 %0, %1, ror #8" : "=r"(r) : "r"(x));
  return r;
}

}  // namespace detail

template <int In, int Out, typename WeightT>
inline void Dense<In, Out, WeightT>::forward_dsp(const Params& p, const q15_t* in,
                                                 q15_t* out) noexcept {
  const WeightT* w = p.weights;
  for (int g = 0; g < kGroups; ++g) {
    std::int64_t acc[kRows];
    for (int r = 0; r < kRows; ++r) {
      const int o = g * kRows + r;
      acc[r] = (p.bias != nullptr && o < Out) ? p.bias[o] : 0;
    }
    if constexpr (std::is_same_v<WeightT, std::int16_t>) {
      std::int64_t a0 = acc[0], a1 = acc[1];
      const q15_t* x = in;
      for (int c = 0; c < kChunks; ++c) {
        const std::uint32_t x01 = detail::load_word(x);
        const std::uint32_t x23 = detail::load_word(x + 2);
        const std::uint32_t w0 = detail::load_word(w);
        const std::uint32_t w1 = detail::load_word(w + 2);
        const std::uint32_t w2 = detail::load_word(w + 4);
        const std::uint32_t w3 = detail::load_word(w + 6);
        a0 = __smlald(static_cast<std::int32_t>(w0), static_cast<std::int32_t>(x01), a0);
        a0 = __smlald(static_cast<std::int32_t>(w1), static_cast<std::int32_t>(x23), a0);
        a1 = __smlald(static_cast<std::int32_t>(w2), static_cast<std::int32_t>(x01), a1);
        a1 = __smlald(static_cast<std::int32_t>(w3), static_cast<std::int32_t>(x23), a1);
        x += 4;
        w += 8;
      }
      acc[0] = a0;
      acc[1] = a1;
    } else {
      // int8 weights: blocks of at most 64 chunks (256 inputs) in 32-bit SMLAD accumulators.
      int c = 0;
      const q15_t* x = in;
      while (c < kChunks) {
        const int end = (kChunks - c > 64) ? c + 64 : kChunks;
        std::int32_t s0 = 0, s1 = 0, s2 = 0, s3 = 0;
        for (; c < end; ++c) {
          const std::int32_t x01 = static_cast<std::int32_t>(detail::load_word(x));
          const std::int32_t x23 = static_cast<std::int32_t>(detail::load_word(x + 2));
          const std::uint32_t w0 = detail::load_word(w);
          const std::uint32_t w1 = detail::load_word(w + 4);
          const std::uint32_t w2 = detail::load_word(w + 8);
          const std::uint32_t w3 = detail::load_word(w + 12);
          s0 = __smlad(static_cast<std::int32_t>(__sxtb16(static_cast<std::int32_t>(w0))), x01, s0);
          s0 = __smlad(static_cast<std::int32_t>(detail::sxtb16_ror8(w0)), x23, s0);
          s1 = __smlad(static_cast<std::int32_t>(__sxtb16(static_cast<std::int32_t>(w1))), x01, s1);
          s1 = __smlad(static_cast<std::int32_t>(detail::sxtb16_ror8(w1)), x23, s1);
          s2 = __smlad(static_cast<std::int32_t>(__sxtb16(static_cast<std::int32_t>(w2))), x01, s2);
          s2 = __smlad(static_cast<std::int32_t>(detail::sxtb16_ror8(w2)), x23, s2);
          s3 = __smlad(static_cast<std::int32_t>(__sxtb16(static_cast<std::int32_t>(w3))), x01, s3);
          s3 = __smlad(static_cast<std::int32_t>(detail::sxtb16_ror8(w3)), x23, s3);
          x += 4;
          w += 16;
        }
        acc[0] += s0;
        acc[1] += s1;
        acc[2] += s2;
        acc[3] += s3;
      }
    }
    accumulate_tail(w, in, acc);
    w += kTailPadded;
    store(p, g, acc, out);
  }
}

}  // namespace quadfx::kern

#endif  // QUADFX_KERNELS_DSP
