// Cortex-M DSP-extension path of Dense::forward (included by dense.hpp; do not include alone).
// Same exact integer sums as forward_portable(), so the outputs are bit-identical.
//
// Inner loops are hand-scheduled Thumb-2 inline assembly, fully unrolled over the layer's
// chunks with .rept (the chunk count is a template constant), because the instruction count
// depends on loading 4 weight words with ONE ldmia and 4 activations with ONE ldrd, which the
// compiler does not do reliably:
//   int16 weights, 2 rows x 4 inputs per chunk: ldrd x, ldmia w{4}, 4 x smlald
//       = 6 instructions per 8 MACs (0.75/MAC), 24 bytes of code per chunk
//   int8 weights, 4 rows x 4 inputs per chunk: ldrd x, ldmia w{4}, 4 x (sxtb16, smlad,
//       sxtb16 ror 8, smlad) = 18 instructions per 16 MACs (1.125/MAC), 72 bytes per chunk
// The asm bodies live in noinline, noclone functions: GCC sizes an asm statement by its line
// count, not by what .rept expands to, so inlined (or const-propagated) into a caller they
// would push the caller's literal pool out of range.
// The int8 loop sums at most 64 chunks (256 inputs) in 32-bit registers from zero:
// |sum| <= 256 * 128 * 32768 = 2^30, exact; the caller folds each block into int64.
#pragma once

#if QUADFX_KERNELS_DSP

namespace quadfx::kern {
namespace detail {

// acc[0..1] (int64, two rows) += the sum over N chunks (fully unrolled with .rept).
// Registers: w r0, x r1, acc r2; accumulators r4:r5, r6:r8; x pair r9, r10;
// weights r3, r11, r12, lr (ldmia loads them in that ascending order). r7 is not touched
// (Thumb frame pointer).
template <int N>
__attribute__((noinline, noclone)) inline void dense16_rows2(const std::int16_t* w, const q15_t* x, std::int64_t* acc) noexcept {
  register const std::int16_t* pw __asm__("r0") = w;
  register const q15_t* px __asm__("r1") = x;
  register std::int64_t* pa __asm__("r2") = acc;
  __asm__ volatile(
      "ldrd r4, r5, [r2]\n"
      "ldrd r6, r8, [r2, #8]\n"
      ".rept %c[n]\n"
      "ldrd r9, r10, [r1], #8\n"
      "ldmia r0!, {r3, r11, r12, lr}\n"
      "smlald r4, r5, r3, r9\n"
      "smlald r4, r5, r11, r10\n"
      "smlald r6, r8, r12, r9\n"
      "smlald r6, r8, lr, r10\n"
      ".endr\n"
      "strd r4, r5, [r2]\n"
      "strd r6, r8, [r2, #8]\n"
      : "+r"(pw), "+r"(px)
      : "r"(pa), [n] "i"(N)
      : "r3", "r4", "r5", "r6", "r8", "r9", "r10", "r11", "r12", "lr", "memory");
}

// s[0..3] = sums of four rows over N chunks, 1 <= N <= 64 (32-bit exact, see above).
// Registers: x pair r4, r5; weights r9-r12; temporary lr; the compiler picks w, x and the
// four sums from the rest (r0-r3, r6, r8). r7 is not touched.
template <int N>
__attribute__((noinline, noclone)) inline void dense8_rows4(const std::int8_t* w, const q15_t* x, std::int32_t* s) noexcept {
  static_assert(N >= 1 && N <= 64, "int8 blocks are 1..64 chunks");
  std::int32_t s0, s1, s2, s3;
  __asm__ volatile(
      "movs %[s0], #0\n"
      "movs %[s1], #0\n"
      "movs %[s2], #0\n"
      "movs %[s3], #0\n"
      ".rept %c[n]\n"
      "ldrd r4, r5, [%[x]], #8\n"
      "ldmia %[w]!, {r9, r10, r11, r12}\n"
      "sxtb16 lr, r9\n"
      "smlad %[s0], lr, r4, %[s0]\n"
      "sxtb16 r9, r9, ror #8\n"
      "smlad %[s0], r9, r5, %[s0]\n"
      "sxtb16 lr, r10\n"
      "smlad %[s1], lr, r4, %[s1]\n"
      "sxtb16 r10, r10, ror #8\n"
      "smlad %[s1], r10, r5, %[s1]\n"
      "sxtb16 lr, r11\n"
      "smlad %[s2], lr, r4, %[s2]\n"
      "sxtb16 r11, r11, ror #8\n"
      "smlad %[s2], r11, r5, %[s2]\n"
      "sxtb16 lr, r12\n"
      "smlad %[s3], lr, r4, %[s3]\n"
      "sxtb16 r12, r12, ror #8\n"
      "smlad %[s3], r12, r5, %[s3]\n"
      ".endr\n"
      : [w] "+r"(w), [x] "+r"(x), [s0] "=&r"(s0), [s1] "=&r"(s1), [s2] "=&r"(s2), [s3] "=&r"(s3)
      : [n] "i"(N)
      : "r4", "r5", "r9", "r10", "r11", "r12", "lr", "memory");
  s[0] = s0;
  s[1] = s1;
  s[2] = s2;
  s[3] = s3;
}

}  // namespace detail

template <int In, int Out, typename WeightT>
inline void Dense<In, Out, WeightT>::forward_dsp(const Params& p, const q15_t* in,
                                                 q15_t* out) noexcept {
  // ldrd/ldmia fault on addresses that are not word aligned: an input that is only 2-byte
  // aligned is copied to an aligned stack buffer first (In * 2 bytes), same result.
  if ((reinterpret_cast<std::uintptr_t>(in) & 3u) != 0) {
    alignas(8) q15_t aligned[In];
    for (int i = 0; i < In; ++i) aligned[i] = in[i];
    forward_dsp(p, aligned, out);
    return;
  }
  const WeightT* w = p.weights;
  for (int g = 0; g < kGroups; ++g) {
    alignas(8) std::int64_t acc[kRows];
    // int16: the asm adds onto acc, which starts at the biases. int8: the biases are added after
    // the 32-bit block sums (the same exact integer), so they are not held across the calls.
    constexpr bool kBiasFirst = std::is_same_v<WeightT, std::int16_t> || kChunks == 0;
    if constexpr (kBiasFirst) {
      start_accumulators(p, g, acc);
    } else {
      for (int r = 0; r < kRows; ++r) acc[r] = 0;
    }
    if constexpr (kChunks > 0) {
      if constexpr (std::is_same_v<WeightT, std::int16_t>) {
        detail::dense16_rows2<kChunks>(w, in, acc);
        w += static_cast<std::size_t>(kChunks) * kRows * kChunk;
      } else {
        constexpr int kFullBlocks = kChunks / 64;
        constexpr int kLastBlock = kChunks % 64;
        alignas(8) std::int32_t s[4];
        for (int blk = 0; blk < kFullBlocks; ++blk) {
          detail::dense8_rows4<64>(w, in + blk * 64 * kChunk, s);
          for (int r = 0; r < 4; ++r) acc[r] += s[r];
          w += static_cast<std::size_t>(64) * kRows * kChunk;
        }
        if constexpr (kLastBlock > 0) {
          detail::dense8_rows4<kLastBlock>(w, in + kFullBlocks * 64 * kChunk, s);
          for (int r = 0; r < 4; ++r) acc[r] += s[r];
          w += static_cast<std::size_t>(kLastBlock) * kRows * kChunk;
        }
        for (int r = 0; r < 4; ++r) acc[r] += row_bias(p, g * kRows + r);
      }
    }
    accumulate_tail(w, in, acc);
    w += kTailPadded;
    store(p, g, acc, out);
  }
}

}  // namespace quadfx::kern

#endif  // QUADFX_KERNELS_DSP
