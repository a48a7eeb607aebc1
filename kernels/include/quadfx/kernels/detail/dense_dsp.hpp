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

// The tail inputs (In % 4 = T, packed per row pair as T words, dense.hpp) of one row pair,
// appended to the chunk loop: x r1 (advanced past the tail), w r0, accumulators r4:r5
// (row 0) and r6:r8 (row 1); scratch r3, r9-r12.
//   T = 1: word [W0 W1] (rows 0, 1), x0 by ldrh: SMLALBB row 0, SMLALTB row 1.
//   T = 2: words [W0a W0b] [W1a W1b], x pair by ldr: one SMLALD per row.
//   T = 3: words [W0a W0b] [W0c W1a] [W1b W1c], x0 x1 by ldr, x2 by ldrh.
#define QUADFX_DENSE16_TAIL0 ""
#define QUADFX_DENSE16_TAIL1 \
  "ldrh r9, [r1], #2\n"      \
  "ldr r3, [r0], #4\n"       \
  "smlalbb r4, r5, r3, r9\n" \
  "smlaltb r6, r8, r3, r9\n"
#define QUADFX_DENSE16_TAIL2 \
  "ldr r9, [r1], #4\n"       \
  "ldmia r0!, {r3, r11}\n"   \
  "smlald r4, r5, r3, r9\n"  \
  "smlald r6, r8, r11, r9\n"
#define QUADFX_DENSE16_TAIL3    \
  "ldr r9, [r1], #4\n"          \
  "ldrh r10, [r1], #2\n"        \
  "ldmia r0!, {r3, r11, r12}\n" \
  "smlald r4, r5, r3, r9\n"     \
  "smlalbb r4, r5, r11, r10\n"  \
  "smlaltb r6, r8, r11, r9\n"   \
  "smlalbt r6, r8, r12, r9\n"   \
  "smlaltb r6, r8, r12, r10\n"

// acc[2g], acc[2g+1] (int64: the accumulator start on entry, the sums on return) for the
// row pairs g < groups (>= 1): N chunks fully unrolled with .rept, then the tail, per pair; x
// is re-read from its start for every pair.
// Registers: w r0, x r1, acc r2 (all three walk), accumulators r4:r5, r6:r8; x pair r9, r10;
// weights r3, r11, r12, lr (ldmia loads them in that ascending order); the end of acc is kept
// on the stack (pushed from r3). r7 is not touched (Thumb frame pointer).
// Per pair: 6 N + 8 instructions + the tail's (4, 4, 8 for T = 1, 2, 3).
#define QUADFX_DENSE16_CHUNK    \
  "ldrd r9, r10, [r1], #8\n"        \
  "ldmia r0!, {r3, r11, r12, lr}\n" \
  "smlald r4, r5, r3, r9\n"         \
  "smlald r4, r5, r11, r10\n"       \
  "smlald r6, r8, r12, r9\n"        \
  "smlald r6, r8, lr, r10\n"
#define QUADFX_DENSE16_PAIR_END     \
  "subw r1, r1, %[xbytes]\n"        \
  "strd r6, r8, [r2, #8]\n"         \
  "strd r4, r5, [r2], #16\n"        \
  "ldr r9, [sp]\n"                  \
  "cmp r2, r9\n"                    \
  "bne 1b\n"                        \
  "add sp, sp, #4\n"
#if !defined(QUADFX_KERNELS_SMALL)
#define QUADFX_DENSE16_PAIRS(TAIL)  \
  "push {r3}\n"                     \
  "1:\n"                            \
  "ldrd r4, r5, [r2]\n"             \
  "ldrd r6, r8, [r2, #8]\n"         \
  ".rept %c[n]\n" QUADFX_DENSE16_CHUNK ".endr\n" TAIL QUADFX_DENSE16_PAIR_END
#else
// Size-optimised variant (QUADFX_KERNELS_SMALL): 4 chunks per loop iteration, the N % 4 others
// unrolled; the loop's end (x after the looped chunks) is pushed per pair. 3 instructions per
// 4 chunks and 3 per pair more; at most 7 chunks of code (168 bytes) per layer.
#define QUADFX_DENSE16_PAIRS(TAIL)                                           \
  "push {r3}\n"                                                              \
  "1:\n"                                                                     \
  "ldrd r4, r5, [r2]\n"                                                      \
  "ldrd r6, r8, [r2, #8]\n"                                                  \
  "addw r9, r1, %[loopbytes]\n"                                              \
  "push {r9}\n"                                                              \
  "cmp r1, r9\n"                                                             \
  "beq 3f\n"                                                                 \
  "2:\n"                                                                     \
  ".rept 4\n" QUADFX_DENSE16_CHUNK ".endr\n"                                 \
  "ldr r9, [sp]\n"                                                           \
  "cmp r1, r9\n"                                                             \
  "bne 2b\n"                                                                 \
  "3:\n"                                                                     \
  "add sp, sp, #4\n"                                                         \
  ".rept %c[nrest]\n" QUADFX_DENSE16_CHUNK ".endr\n" TAIL QUADFX_DENSE16_PAIR_END
#endif

template <int N, int T>
__attribute__((noinline, noclone)) inline void dense16_pairs(const std::int16_t* w, const q15_t* x,
                                                             std::int64_t* acc, int groups) noexcept {
  static_assert(T >= 0 && T <= 3, "the tail is In % 4");
  constexpr int kXBytes = 8 * N + 2 * T;
  static_assert(kXBytes <= 4095, "dense16_pairs rewinds x with a 12-bit immediate (In <= 2047)");
  register const std::int16_t* pw __asm__("r0") = w;
  register const q15_t* px __asm__("r1") = x;
  register std::int64_t* pa __asm__("r2") = acc;
  register std::int64_t* pend __asm__("r3") = acc + 2 * groups;
#define QUADFX_DENSE16_OPERANDS                                \
  : "+r"(pw), "+r"(px), "+r"(pa), "+r"(pend)                   \
  : [n] "i"(N), [xbytes] "i"(kXBytes), [loopbytes] "i"(32 * (N / 4)), [nrest] "i"(N % 4) \
  : "r4", "r5", "r6", "r8", "r9", "r10", "r11", "r12", "lr", "memory", "cc"
  if constexpr (T == 0) __asm__ volatile(QUADFX_DENSE16_PAIRS(QUADFX_DENSE16_TAIL0) QUADFX_DENSE16_OPERANDS);
  else if constexpr (T == 1) __asm__ volatile(QUADFX_DENSE16_PAIRS(QUADFX_DENSE16_TAIL1) QUADFX_DENSE16_OPERANDS);
  else if constexpr (T == 2) __asm__ volatile(QUADFX_DENSE16_PAIRS(QUADFX_DENSE16_TAIL2) QUADFX_DENSE16_OPERANDS);
  else __asm__ volatile(QUADFX_DENSE16_PAIRS(QUADFX_DENSE16_TAIL3) QUADFX_DENSE16_OPERANDS);
#undef QUADFX_DENSE16_OPERANDS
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

// y[r] = requantize(acc[r], rq[r]) for the leading rows whose total shift T = 31 + s is above
// 32 and whose Y = floor(acc * m / 2^32) fits int32 (qformat.hpp's fast path, extended to any
// int64 acc): stops at the first other row and returns how many rows it wrote (rows >= 1).
// Y: SMMUL when acc fits int32; otherwise, with acc = a1 2^32 + a0 (a0 unsigned),
// Y = a1 m + floor(a0 m / 2^32) (UMULL, then SMLAL of a1 m onto the high word).
// With k = T - 33 = s - 2 >= 0:
//   floor((Y + 2^k) / 2^(k+1)) = floor((floor(Y / 2^k) + 1) / 2)
// (Y = q 2^k + r, r < 2^k: adding r / 2^(k+1) < 1/2 to (q + 1) / 2 crosses no integer),
// so the rounding is one add and SSAT's own shift by 1: 13 instructions per row whose acc
// fits int32, 17 for the others.
inline int requant_rows_fast(const std::int64_t* acc, const Requant* rq, q15_t* y, int rows) noexcept {
  q15_t* const y0 = y;
  q15_t* const end = y + rows;
  std::int32_t lo, hi, m, s, v, t;
  __asm__ volatile(
      "1:\n"
      "ldrd %[lo], %[hi], [%[acc]], #8\n"
      "ldrd %[m], %[s], [%[rq]], #8\n"
      "subs %[s], %[s], #2\n"
      "blt 2f\n"
      "cmp %[hi], %[lo], asr #31\n"
      "bne 3f\n"
      "smmul %[v], %[lo], %[m]\n"
      "4:\n"
      "asr %[v], %[v], %[s]\n"
      "add %[v], %[v], #1\n"
      "ssat %[v], #16, %[v], asr #1\n"
      "strh %[v], [%[y]], #2\n"
      "cmp %[y], %[end]\n"
      "bne 1b\n"
      "b 2f\n"
      "3:\n"
      "umull %[t], %[v], %[lo], %[m]\n"
      "movs %[t], #0\n"
      "smlal %[v], %[t], %[hi], %[m]\n"
      "cmp %[t], %[v], asr #31\n"
      "beq 4b\n"
      "2:\n"
      : [acc] "+r"(acc), [rq] "+r"(rq), [y] "+r"(y), [lo] "=&r"(lo), [hi] "=&r"(hi), [m] "=&r"(m), [s] "=&r"(s),
        [v] "=&r"(v), [t] "=&r"(t)
      : [end] "r"(end)
      : "memory", "cc");
  return static_cast<int>(y - y0);
}

/// out[r] = requantize(acc[r], rq[r]) for r < rows: the fast rows in asm, the others in C.
inline void requant_rows_dsp(const std::int64_t* acc, const Requant* rq, q15_t* out, int rows) noexcept {
  int r = 0;
  while (r < rows) {
    r += requant_rows_fast(acc + r, rq + r, out + r, rows - r);
    if (r < rows) {
      out[r] = requantize(acc[r], rq[r]);
      ++r;
    }
  }
}

}  // namespace detail

template <int In, int Out, typename WeightT>
inline void Dense<In, Out, WeightT>::requantize_rows(const Params& p, int o0, int n, const std::int64_t* acc,
                                                     q15_t* out) noexcept {
  const int rows = (o0 + n < Out) ? n : Out - o0;
  if (rows > 0) detail::requant_rows_dsp(acc, p.requant + o0, out + o0, rows);
}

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
  if constexpr (std::is_same_v<WeightT, std::int16_t>) {
    // Blocks of kBlockPairs row pairs: accumulator start, one asm call for the block's MACs,
    // requantisation of its rows (128 bytes of accumulators on the stack).
    constexpr int kBlockPairs = 8;
    alignas(8) std::int64_t acc[2 * kBlockPairs];
    for (int g0 = 0; g0 < kGroups; g0 += kBlockPairs) {
      const int pairs = (kGroups - g0 < kBlockPairs) ? kGroups - g0 : kBlockPairs;
      start_accumulators(p, 2 * g0, 2 * pairs, acc);
      detail::dense16_pairs<kChunks, kTail>(w, in, acc, pairs);
      w += static_cast<std::size_t>(pairs) * kGroupStride;
      requantize_rows(p, 2 * g0, 2 * pairs, acc, out);
    }
  } else {
    for (int g = 0; g < kGroups; ++g) {
      alignas(8) std::int64_t acc[kRows];
      start_accumulators(p, g * kRows, kRows, acc);
      if constexpr (kChunks > 0) {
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
      }
      accumulate_tail(w, in, acc);
      w += kTailPadded;
      requantize_rows(p, g * kRows, kRows, acc, out);
    }
  }
}

}  // namespace quadfx::kern

#endif  // QUADFX_KERNELS_DSP
