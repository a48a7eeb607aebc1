// Cortex-M DSP-extension path of Dense::forward (included by dense.hpp; do not include alone).
// Same exact integer sums as forward_portable(), so the outputs are bit-identical.
//
// Inner loops are hand-scheduled Thumb-2 inline assembly, fully unrolled over the layer's
// chunks with .rept (the chunk count is a template constant), because the instruction count
// depends on loading 4 weight words with ONE ldmia and 4 activations with ONE ldrd, which the
// compiler does not do reliably:
//   int16 weights, 2 rows x 8 inputs per step (dense16_rows, the whole layer in one call):
//       ldmia x{4}, 2 x (ldmia w{4}, 4 x smlald) = 11 instructions per 16 MACs (0.6875/MAC),
//       44 bytes of code per 8 inputs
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

// The int16 layer, one asm call for all its row pairs: per pair the accumulator start (the two
// rows' int64 biases), the MACs over 8 inputs at a time, the tail inputs, the requantisation of
// both rows, the two stores.
// Registers in the MAC loop (all 14 but sp, pc): w r0, x r1, accumulators r2:r3 (row 0) and
// r4:r5 (row 1), 8 activations r6-r9, 4 weight words r10-r12, lr. r7 (the Thumb frame pointer
// when there is one) is saved and restored by the asm itself, so the compiler never sees it
// change. The per-call pointers live in a frame the asm copies onto the stack (Dense16Frame):
//   [sp] bias (advanced by the stride per pair), [sp+4] stride (16, or 0 for a zero bias),
//   [sp+8] requant, [sp+12] y, [sp+16] y end, [sp+20] x loop end (size variant), [sp+28] r7.
// Two chunks (8 inputs, 16 MACs, the packed layout's chunk c and c + 1: row 0 then row 1 of each):
//   ldmia x {4}, ldmia w {4}, 4 smlald, ldmia w {4}, 4 smlald = 11 instructions (0.6875/MAC);
//   an odd last chunk: ldrd x, ldmia w {4}, 4 smlald = 6.
// The tail inputs (In % 4 = T, packed per row pair as T words, dense.hpp):
//   T = 1: word [W0 W1] (rows 0, 1), x0 by ldrh: SMLALBB row 0, SMLALTB row 1.
//   T = 2: words [W0a W0b] [W1a W1b], x pair by ldr: one SMLALD per row.
//   T = 3: words [W0a W0b] [W0c W1a] [W1b W1c], x0 x1 by ldr, x2 by ldrh.
// Requantisation of a row (requant_rows_fast's integers, below): 10 instructions when the
// total shift is above 32 and acc fits int32, 5 more for a wider acc whose Y fits int32; any
// other row calls requant_row_c (requantize() in C) from the asm (r0, r1 saved around it).
// Per pair: 4 (bias) + the chunks + the tail + 1 (x rewind) + 1 (ldm) + 2 x 10 + 3 = 29 + MACs.
#define QUADFX_DENSE16_TAIL0 ""
#define QUADFX_DENSE16_TAIL1 \
  "ldrh r6, [r1], #2\n"      \
  "ldr r10, [r0], #4\n"      \
  "smlalbb r2, r3, r10, r6\n" \
  "smlaltb r4, r5, r10, r6\n"
#define QUADFX_DENSE16_TAIL2 \
  "ldr r6, [r1], #4\n"       \
  "ldmia r0!, {r10, r11}\n"  \
  "smlald r2, r3, r10, r6\n" \
  "smlald r4, r5, r11, r6\n"
#define QUADFX_DENSE16_TAIL3     \
  "ldr r6, [r1], #4\n"           \
  "ldrh r7, [r1], #2\n"          \
  "ldmia r0!, {r10, r11, r12}\n" \
  "smlald r2, r3, r10, r6\n"     \
  "smlalbb r2, r3, r11, r7\n"    \
  "smlaltb r4, r5, r11, r6\n"    \
  "smlalbt r4, r5, r12, r6\n"    \
  "smlaltb r4, r5, r12, r7\n"
#define QUADFX_DENSE16_CHUNK2          \
  "ldmia r1!, {r6, r7, r8, r9}\n"      \
  "ldmia r0!, {r10, r11, r12, lr}\n"   \
  "smlald r2, r3, r10, r6\n"           \
  "smlald r2, r3, r11, r7\n"           \
  "smlald r4, r5, r12, r6\n"           \
  "smlald r4, r5, lr, r7\n"            \
  "ldmia r0!, {r10, r11, r12, lr}\n"   \
  "smlald r2, r3, r10, r8\n"           \
  "smlald r2, r3, r11, r9\n"           \
  "smlald r4, r5, r12, r8\n"           \
  "smlald r4, r5, lr, r9\n"
#define QUADFX_DENSE16_CHUNK1          \
  "ldrd r6, r7, [r1], #8\n"            \
  "ldmia r0!, {r10, r11, r12, lr}\n"   \
  "smlald r2, r3, r10, r6\n"           \
  "smlald r2, r3, r11, r7\n"           \
  "smlald r4, r5, r12, r6\n"           \
  "smlald r4, r5, lr, r7\n"
// One row: acc LO:HI, requant pointer r8 (walks), y r9 (walks); m r11, shift r12, value lr.
// Labels: SLOW (C), WIDE (64-bit acc), BACK (shift and round), STORE.
#define QUADFX_DENSE16_ROW(LO, HI, SLOW, WIDE, BACK, STORE, ELU, ELUDONE) \
  "ldrd r11, r12, [r8], #8\n"                               \
  "subs r12, r12, #2\n"                                     \
  "blt " SLOW "f\n"                                         \
  "cmp " HI ", " LO ", asr #31\n"                           \
  "bne " WIDE "f\n"                                         \
  "smmul lr, " LO ", r11\n"                                 \
  BACK ":\n"                                                \
  "asr lr, lr, r12\n"                                       \
  "add lr, lr, #1\n"                                        \
  "ssat lr, #16, lr, asr #1\n"                              \
  STORE ":\n"                                               \
  ".if %c[elu]\n"                                           \
  "cmp lr, #0\n"                                            \
  "blt " ELU "f\n"                                          \
  ".endif\n"                                                \
  ELUDONE ":\n"                                             \
  "strh lr, [r9], #2\n"
#define QUADFX_DENSE16_ROW_SLOW(LO, HI, SLOW, WIDE, BACK, STORE, ELU, ELUDONE) \
  WIDE ":\n"                                                     \
  "push {r6, r7}\n"                                              \
  "umull r6, lr, " LO ", r11\n"                                  \
  "movs r7, #0\n"                                                \
  "smlal lr, r7, " HI ", r11\n"                                  \
  "cmp r7, lr, asr #31\n"                                        \
  "pop {r6, r7}\n"                                               \
  "beq " BACK "b\n"                                              \
  SLOW ":\n"                                                     \
  "push {r0, r1}\n"                                              \
  "mov r0, " LO "\n"                                             \
  "mov r1, " HI "\n"                                             \
  "sub r2, r8, #8\n"                                             \
  "bl %c[slow]\n"                                                \
  "mov lr, r0\n"                                                 \
  "pop {r0, r1}\n"                                               \
  "b " STORE "b\n"                                              \
  ".if %c[elu]\n"                                               \
  ELU ":\n"                                                     \
  "rsb r2, lr, #0\n"                                            \
  ".if %c[fb]\n"                                                \
  "lsr r3, r2, #%c[fb]\n"                                       \
  ".else\n"                                                     \
  "mov r3, r2\n"                                                \
  ".endif\n"                                                    \
  ".if %c[clamp]\n"                                             \
  "cmp r3, #1024\n"                                             \
  "it gt\n"                                                     \
  "movgt r3, #1024\n"                                           \
  ".endif\n"                                                    \
  "ldr r11, [sp, #24]\n"                                        \
  "add r11, r11, r3, lsl #1\n"                                  \
  "ldrsh r3, [r11]\n"                                           \
  ".if %c[fb]\n"                                                \
  "ldrsh r11, [r11, #2]\n"                                      \
  "sub r11, r11, r3\n"                                          \
  "ubfx r2, r2, #0, #%c[fb]\n"                                  \
  "mul r11, r11, r2\n"                                          \
  "add r11, r11, #%c[fbround]\n"                                \
  "add r3, r3, r11, asr #%c[fb]\n"                              \
  ".endif\n"                                                    \
  ".if %c[outshift]\n"                                          \
  "add r3, r3, #%c[outround]\n"                                 \
  "asr lr, r3, #%c[outshift]\n"                                 \
  ".else\n"                                                     \
  "mov lr, r3\n"                                                \
  ".endif\n"                                                    \
  "b " ELUDONE "b\n"                                            \
  ".endif\n"
#if !defined(QUADFX_KERNELS_SMALL)
// Fully unrolled: N / 2 chunk pairs, then an odd chunk.
#define QUADFX_DENSE16_MACS                         \
  ".rept %c[pairs]\n" QUADFX_DENSE16_CHUNK2 ".endr\n" \
  ".rept %c[odd]\n" QUADFX_DENSE16_CHUNK1 ".endr\n"
#else
// Size-optimised variant (QUADFX_KERNELS_SMALL): 2 chunk pairs (4 chunks) per loop iteration,
// ended by x reaching the loop end ([sp+20]: 3 instructions per iteration), then the N % 4
// chunks unrolled; at most 4 chunk pairs of code per layer.
#define QUADFX_DENSE16_MACS                              \
  ".if %c[loops]\n"                                      \
  "2:\n"                                                 \
  ".rept 2\n" QUADFX_DENSE16_CHUNK2 ".endr\n"            \
  "ldr r6, [sp, #20]\n"                                  \
  "cmp r1, r6\n"                                         \
  "bne 2b\n"                                             \
  ".endif\n"                                             \
  ".rept %c[restpairs]\n" QUADFX_DENSE16_CHUNK2 ".endr\n" \
  ".rept %c[odd]\n" QUADFX_DENSE16_CHUNK1 ".endr\n"
#endif
#define QUADFX_DENSE16_LAYER(TAIL)                                  \
  "push {r7}\n"                                                     \
  "ldm r2, {r6, r7, r8, r9, r10, r11, r12}\n"                       \
  "push {r6, r7, r8, r9, r10, r11, r12}\n"                          \
  "1:\n"                                                            \
  "ldrd r2, r3, [r6]\n"                                             \
  "ldrd r4, r5, [r6, #8]\n"                                         \
  "add r6, r6, r7\n"                                                \
  "str r6, [sp]\n" QUADFX_DENSE16_MACS TAIL                         \
  "subw r1, r1, %[xbytes]\n"                                        \
  "ldm sp, {r6, r7, r8, r9, r10}\n"                                 \
  QUADFX_DENSE16_ROW("r2", "r3", "50", "60", "70", "80", "90", "92")            \
  QUADFX_DENSE16_ROW("r4", "r5", "51", "61", "71", "81", "91", "93")            \
  "cmp r9, r10\n"                                                   \
  "strd r8, r9, [sp, #8]\n"                                         \
  "bne 1b\n"                                                        \
  "b 9f\n"                                                          \
  QUADFX_DENSE16_ROW_SLOW("r2", "r3", "50", "60", "70", "80", "90", "92")       \
  QUADFX_DENSE16_ROW_SLOW("r4", "r5", "51", "61", "71", "81", "91", "93")       \
  "9:\n"                                                            \
  "add sp, sp, #28\n"                                               \
  "pop {r7}\n"

/// What the int16 layer asm reads: see QUADFX_DENSE16_LAYER (the order is the asm's).
struct alignas(8) Dense16Frame {
  const std::int64_t* bias;  // 2 int64 per pair, or a zero pair with stride 0
  std::int32_t bias_stride;  // bytes: 16, or 0
  const Requant* rq;
  q15_t* y;
  q15_t* y_end;              // y + 2 * pairs (pairs >= 1)
  const q15_t* x_loop_end;   // size variant: x + 16 * (N / 4)
  const q15_t* elu_table;    // the expm1 table when the layer's ELU is fused (EluFrac >= 6)
};

/// A zero accumulator start for a layer without bias (stride 0).
alignas(8) inline constexpr std::int64_t kZeroBiasPair[2] = {0, 0};

/// requantize() of one row for the asm's rare rows (total shift 32 or less, or a Y beyond int32).
__attribute__((noinline)) inline q15_t requant_row_c(std::int64_t acc, const Requant* rq) noexcept {
  return requantize(acc, *rq);
}

// The rows of f (pairs of them, f->y_end - f->y = 2 * pairs) over N chunks and T tail inputs;
// EluFrac in [6, 15]: each output then goes through elu_q<EluFrac> (activations.hpp) before its
// store, the same integers (x >= 0 kept: 2 instructions; x < 0: the table interpolated on
// u = -x, index u >> (F - 6) clamped to the table's last point for F < 11, whose guard entry
// gives a zero difference, then the rounding shift to Q(15-F).F: 15 - 19 more).
template <int N, int T, int EluFrac = -1>
__attribute__((noinline, noclone)) inline void dense16_rows(const std::int16_t* w, const q15_t* x,
                                                            const Dense16Frame* f) noexcept {
  static_assert(T >= 0 && T <= 3, "the tail is In % 4");
  constexpr int kXBytes = 8 * N + 2 * T;
  static_assert(kXBytes <= 4095, "dense16_rows rewinds x with a 12-bit immediate (In <= 2047)");
  static_assert(EluFrac == -1 || (EluFrac >= 6 && EluFrac <= 15), "the fused ELU covers Q9.6 .. Q0.15");
  constexpr bool kElu = EluFrac >= 6;
  constexpr int kFb = kElu ? EluFrac - 6 : 0;
  constexpr int kOutShift = kElu ? 15 - EluFrac : 0;
  register const std::int16_t* pw __asm__("r0") = w;
  register const q15_t* px __asm__("r1") = x;
  register const Dense16Frame* pf __asm__("r2") = f;
#if defined(__ARM_FP)
#define QUADFX_DENSE16_FP_CLOBBERS , "d0", "d1", "d2", "d3", "d4", "d5", "d6", "d7"
#else
#define QUADFX_DENSE16_FP_CLOBBERS
#endif
#define QUADFX_DENSE16_OPERANDS                                                                       \
  : "+r"(pw), "+r"(px), "+r"(pf)                                                                      \
  : [pairs] "i"(N / 2), [odd] "i"(N % 2), [loops] "i"(N / 4), [restpairs] "i"((N % 4) / 2),           \
    [xbytes] "i"(kXBytes), [slow] "i"(&requant_row_c), [elu] "i"(kElu ? 1 : 0), [fb] "i"(kFb),         \
    [clamp] "i"(kElu && EluFrac < 11 ? 1 : 0), [fbround] "i"(kFb > 0 ? 1 << (kFb - 1) : 0),           \
    [outshift] "i"(kOutShift), [outround] "i"(kOutShift > 0 ? 1 << (kOutShift - 1) : 0)               \
  : "r3", "r4", "r5", "r6", "r8", "r9", "r10", "r11", "r12", "lr", "memory", "cc" QUADFX_DENSE16_FP_CLOBBERS
  if constexpr (T == 0) __asm__ volatile(QUADFX_DENSE16_LAYER(QUADFX_DENSE16_TAIL0) QUADFX_DENSE16_OPERANDS);
  else if constexpr (T == 1) __asm__ volatile(QUADFX_DENSE16_LAYER(QUADFX_DENSE16_TAIL1) QUADFX_DENSE16_OPERANDS);
  else if constexpr (T == 2) __asm__ volatile(QUADFX_DENSE16_LAYER(QUADFX_DENSE16_TAIL2) QUADFX_DENSE16_OPERANDS);
  else __asm__ volatile(QUADFX_DENSE16_LAYER(QUADFX_DENSE16_TAIL3) QUADFX_DENSE16_OPERANDS);
#undef QUADFX_DENSE16_OPERANDS
#undef QUADFX_DENSE16_FP_CLOBBERS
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
// fits int32, 17 for the others (the C path's requantize_rows, the MVE intrinsics path's and the
// breakdown's; the int16 asm layers carry the same steps inline, 10 per row).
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
  forward_dsp_elu<-1>(p, in, out);
}

template <int In, int Out, typename WeightT>
template <int EluFrac>
inline void Dense<In, Out, WeightT>::dense16_from(const Params& p, const q15_t* in, q15_t* out,
                                                  int first_pair) noexcept {
  // One asm call for the whole row pairs from first_pair on; an odd last row runs as a pair of
  // its own into a local buffer (row Out - 1 and the zero padding row of its group).
  constexpr int kPairs = Out / 2;
  const bool has_bias = p.bias != nullptr;
  const q15_t* const elu_table = detail::kExpm1Table.v;
  const std::int16_t* const w = p.weights;
  if (first_pair < kPairs) {
    const int o0 = 2 * first_pair;
    const detail::Dense16Frame f{has_bias ? p.bias + o0 : detail::kZeroBiasPair, has_bias ? 16 : 0, p.requant + o0,
                                 out + o0, out + 2 * kPairs, in + 16 * (kChunks / 4), elu_table};
    detail::dense16_rows<kChunks, kTail, EluFrac>(w + static_cast<std::size_t>(first_pair) * kGroupStride, in, &f);
  }
  if constexpr (Out % 2 != 0) {
    alignas(8) const std::int64_t bias[2] = {has_bias ? p.bias[Out - 1] : 0, 0};
    const Requant rq[2] = {p.requant[Out - 1], Requant{1 << 30, 2}};
    alignas(4) q15_t y[2];
    const detail::Dense16Frame f{bias, 0, rq, y, y + 2, in + 16 * (kChunks / 4), elu_table};
    detail::dense16_rows<kChunks, kTail, EluFrac>(w + static_cast<std::size_t>(kPairs) * kGroupStride, in, &f);
    out[Out - 1] = y[0];
  }
}

template <int In, int Out, typename WeightT>
template <int EluFrac>
inline void Dense<In, Out, WeightT>::forward_dsp_elu(const Params& p, const q15_t* in,
                                                     q15_t* out) noexcept {
  static_assert(EluFrac == -1 || std::is_same_v<WeightT, std::int16_t>, "the fused ELU is the int16 path's");
  // ldrd/ldmia fault on addresses that are not word aligned: an input that is only 2-byte
  // aligned is copied to an aligned stack buffer first (In * 2 bytes), same result.
  if ((reinterpret_cast<std::uintptr_t>(in) & 3u) != 0) {
    alignas(8) q15_t aligned[In];
    for (int i = 0; i < In; ++i) aligned[i] = in[i];
    forward_dsp_elu<EluFrac>(p, aligned, out);
    return;
  }
  const WeightT* w = p.weights;
  if constexpr (std::is_same_v<WeightT, std::int16_t>) {
    dense16_from<EluFrac>(p, in, out, 0);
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
