// Armv8.1-M MVE (Helium) path of Dense::forward (included by dense.hpp; do not include alone).
// Same exact integer sums as forward_portable(), so the outputs are bit-identical.
//
// It reads the packed layout the DSP path reads (dense.hpp), so the generated weights are the
// same for every target. One VMLALDAVA.S16 adds the 8 products of two int16 vectors to a
// 64-bit accumulator (exact: 8 products of at most 2^30). The 8 weights of one row over two
// consecutive chunks (inputs 8k .. 8k+7) are not contiguous in the packed layout, so they are
// fetched with one gather load:
//   int16 weights (2 rows per group, chunk c = 8 halfwords: row 0's 4, row 1's 4):
//       row r, chunks 2k, 2k+1: the words at bytes 32k + 8r + {0, 4, 16, 20}; the layer asm
//       gathers them from a vector of 4 addresses with writeback (VLDRW.U32 q, [qN, #32]!), the
//       intrinsics by a halfword gather of constant offsets (VLDRH)
//   int8 weights (4 rows per group, chunk c = 16 bytes: row r's word W0 W2 W1 W3 at 4r):
//       row r, chunks 2k, 2k+1: bytes 32k + {4r, 4r+2, 4r+1, 4r+3, 16 + the same}, sign-
//       extended to int16 by the gather (VLDRB.S16)
// int16: two groups (4 rows) per pass share the activation vector: 1 + 4 x (gather, VMLALDAVA)
// = 9 instructions per 32 MACs in the asm's loop body (one vector of addresses per group: row 1
// of a group reads row 0's words + 8); int8: one group (4 rows), one more for the pointer. In the intrinsics, an odd last chunk loads 4 activations (the other lanes zero)
// and the same gathers (their lanes 4..7 read the chunk's own weights again, multiplied by
// zero). The In % 4 tail inputs and the accumulator start are shared with the DSP path
// (dense.hpp, detail/dense_dsp.hpp); the asm layers requantise 4 rows per vector (below), the
// DSP asm's scalar rows where that does not apply.
#pragma once

#if QUADFX_KERNELS_MVE

namespace quadfx::kern {
namespace detail {

/// Gather offsets of row r of a group over two chunks (halfword indices for int16 weights,
/// byte offsets for int8); `single` repeats the first chunk's (an odd last chunk).
template <typename WeightT>
inline uint16x8_t mve_row_offsets(int r, bool single) noexcept {
  alignas(8) std::uint16_t o[8];
  for (int k = 0; k < 4; ++k) {
    if constexpr (std::is_same_v<WeightT, std::int16_t>) {
      o[k] = static_cast<std::uint16_t>(4 * r + k);
      o[4 + k] = static_cast<std::uint16_t>((single ? 0 : 8) + 4 * r + k);
    } else {
      const int slot = k == 1 ? 2 : (k == 2 ? 1 : k);  // PackTraits<int8_t>::slot
      o[k] = static_cast<std::uint16_t>(4 * r + slot);
      o[4 + k] = static_cast<std::uint16_t>((single ? 0 : 16) + 4 * r + slot);
    }
  }
  return vld1q_u16(o);
}

inline int16x8_t mve_gather(const std::int16_t* base, uint16x8_t off) noexcept {
  return vldrhq_gather_shifted_offset_s16(base, off);
}
inline int16x8_t mve_gather(const std::int8_t* base, uint16x8_t off) noexcept {
  return vldrbq_gather_offset_s16(base, off);
}

// The int16 layer in one asm call, 4 rows (two packed groups) per pass, for layers with an even
// chunk count and In % 4 in {0, 2}. Per pass: the 4 rows' int64 biases by one LDM (bias r0, with
// writeback when the layer has a bias, from a zero quad otherwise), per chunk pair one activation
// vector (VLDRH at a constant offset from x for up to 16 pairs, so x needs no rewind; post-
// increment beyond) and per row one word gather from a vector of 4 addresses (row 0 of a group:
// VLDRW.U32 q, [qN, #32]!, pre-index writeback: the row's two words of chunk 2k and two of chunk
// 2k+1, i.e. its 8 weights in input order; row 1: the same addresses + 8, no writeback; bases q4
// for rows 0 - 1 and q6 for rows 2 - 3, one group stride on) and one VMLALDAVA into the row's
// register pair: 9 instructions per 32 MACs; the tail pair by SMLALD (addresses from lane 0 of
// q4 / q6); the two bases moved on to the next pass by 2 VADDs; the requantisation of the 4 rows
// vectorised (below; the scalar rows of the DSP asm, slow rows calling requant_row_c, when it does
// not apply); the pass loop closed by LE (LR counts the passes) in layers without the tail pair
// (which needs LR) and of at most 64 chunks, by a compare with y end otherwise. Accumulators
// r2:r3, r4:r5, r6:r7, r8:r9 (r7 saved by the asm), bias r0, x r1, requant r10, scratch r11, r12
// (and lr without LE). Frame (Mve16Frame, copied onto the stack): [sp] bias, [sp+4] bias stride,
// [sp+8] requant, [sp+12] y, [sp+16] y end, [sp+20] offsets (bytes), [sp+24] passes, [sp+28] r7.
#define QUADFX_MVE16_ROW(LO, HI, SLOW, WIDE, BACK, STORE) \
  "ldrd r11, r12, [r10], #8\n"                            \
  "subs r12, r12, #2\n"                                   \
  "blt " SLOW "f\n"                                       \
  "cmp " HI ", " LO ", asr #31\n"                         \
  "bne " WIDE "f\n"                                       \
  "smmul lr, " LO ", r11\n"                               \
  BACK ":\n"                                              \
  "asr lr, lr, r12\n"                                     \
  "add lr, lr, #1\n"                                      \
  "ssat lr, #16, lr, asr #1\n"                            \
  STORE ":\n"
// A row whose Y = floor(acc * m / 2^32) exceeds int32 (shift s >= 2): Y in T1:lr, the same
// rounding shift in 64 bits (ASRL by s - 2, + 1 with carry, ASRL #1), then sat16 (SSAT when the
// result fits int32, the rail of its sign otherwise); a shift below 2 calls requant_row_c.
#define QUADFX_MVE16_ROW_SLOW(LO, HI, T0, T1, SLOW, WIDE, BACK, STORE, W64, SAT) \
  WIDE ":\n"                                                           \
  "push {" T0 ", " T1 "}\n"                                            \
  "umull " T0 ", lr, " LO ", r11\n"                                    \
  "movs " T1 ", #0\n"                                                  \
  "smlal lr, " T1 ", " HI ", r11\n"                                    \
  "cmp " T1 ", lr, asr #31\n"                                          \
  "bne " W64 "f\n"                                                     \
  "pop {" T0 ", " T1 "}\n"                                             \
  "b " BACK "b\n"                                                      \
  W64 ":\n"                                                            \
  "asrl lr, " T1 ", r12\n"                                             \
  "adds lr, lr, #1\n"                                                  \
  "adc " T1 ", " T1 ", #0\n"                                           \
  "asrl lr, " T1 ", #1\n"                                              \
  "cmp " T1 ", lr, asr #31\n"                                          \
  "bne " SAT "f\n"                                                     \
  "pop {" T0 ", " T1 "}\n"                                             \
  "ssat lr, #16, lr\n"                                                 \
  "b " STORE "b\n"                                                     \
  SAT ":\n"                                                            \
  "cmp " T1 ", #0\n"                                                   \
  "pop {" T0 ", " T1 "}\n"                                             \
  "ite ge\n"                                                           \
  "mvnge lr, #0x80000000\n"                                            \
  "movlt lr, #0x80000000\n"                                            \
  "ssat lr, #16, lr\n"                                                 \
  "b " STORE "b\n"                                                     \
  SLOW ":\n"                                                           \
  "push {r0, r1, r2, r3}\n"                                            \
  "mov r0, " LO "\n"                                                   \
  "mov r1, " HI "\n"                                                   \
  "sub r2, r10, #8\n"                                                  \
  "bl %c[slow]\n"                                                      \
  "mov lr, r0\n"                                                       \
  "pop {r0, r1, r2, r3}\n"                                             \
  "b " STORE "b\n"
// The 4 rows of a pass requantised together when every acc fits int32 and every shift s is at
// least 2 (the usual case; otherwise out of line at 43: the 64-bit vector requantisation or the
// scalar rows): m and s de-interleaved by VLD20/VLD21 (q2, q3), the shift check by VMINV (the
// minimum of r11 and the shifts: R11 = "movs r11, #2" sets r11 first, or "" where the asm keeps
// r11 = 2 between passes, set before the loop and again at the end of the out-of-line paths;
// r11 is 2 then if and only if every shift is at least 2) chained with the four int32 checks of
// the accumulators in one IT block and one branch, the lo words in one vector (two VMOVs),
// VQDMULH = floor(acc * m / 2^31) per lane (m > 0, so it never saturates), VRSHL by -s = the
// rounding shift by s (computed without overflow), VQMOVNB = sat16, one VSTRH.32 of the 4
// results: 18 - 19 instructions for 4 rows. The same integers as requantize(): floor((floor(x /
// 2^31) + 2^(s-1)) / 2^s) = floor((x + 2^(30+s)) / 2^(31+s)) for s >= 1. (Not VQSHRNB #1:
// binutils 2.40 encodes it as VQRSHRNB #7. The two-lane VMOV takes Rt into lane idx2, Rt2 into
// lane idx; target.kernels checks both against the scalar rows.) Falls through to 42 when done.
#define QUADFX_MVE_REQUANT4(R11, Y)    \
  "vld20.32 {q2, q3}, [r10]\n"         \
  "vld21.32 {q2, q3}, [r10]!\n"        \
  R11                                  \
  "vminv.s32 r11, q3\n"                \
  "cmp r11, #2\n"                      \
  "itttt eq\n"                         \
  "cmpeq r3, r2, asr #31\n"            \
  "cmpeq r5, r4, asr #31\n"            \
  "cmpeq r7, r6, asr #31\n"            \
  "cmpeq r9, r8, asr #31\n"            \
  "bne 43f\n"                          \
  "vmov q0[2], q0[0], r2, r6\n"        \
  "vmov q0[3], q0[1], r4, r8\n"        \
  "vqdmulh.s32 q1, q0, q2\n"           \
  "vneg.s32 q3, q3\n"                  \
  "vrshl.s32 q1, q1, q3\n"             \
  "vqmovnb.s32 q0, q1\n"               \
  QUADFX_MVE_YSTORE_##Y                \
  "42:\n"
// The scalar rows of a pass (out of line; back to 42 with r2 = y after the 4 stores).
// A 64-bit acc in some row: the same vector requantisation on Y = floor(acc * m / 2^32) =
// hi * m + floor(lo * m / 2^32) (VMULH.U32 of lo, VMUL / VMULH.S32 of hi, the carry of the low
// word by VPT + VADDT), taken when every Y fits int32 (the scalar rows' condition; otherwise
// the scalar rows), then VRSHL by 1 - s (= the scalar rows' ASR s - 2, + 1, ASR 1) and VQMOVNB:
// 31 instructions for 4 rows instead of about 68 (q5, which the int16 asm leaves free, and q7,
// which the int8 asm's gathers use, as the temporary: VTMP).
#define QUADFX_MVE_VTMP_SAVE_q5 ""
#define QUADFX_MVE_VTMP_RESTORE_q5 ""
#define QUADFX_MVE_VTMP_SAVE_q7 "sub sp, sp, #16\n" "vstrw.32 q7, [sp]\n"
#define QUADFX_MVE_VTMP_RESTORE_q7 "vldrw.u32 q7, [sp]\n" "add sp, sp, #16\n"
#define QUADFX_MVE_WIDE4(VTMP, Y)                                     \
  "43:\n"                                                             \
  "cmp r11, #2\n"                                                     \
  "blt 41f\n"                                                         \
  QUADFX_MVE_VTMP_SAVE_##VTMP                                         \
  "vmov q0[2], q0[0], r2, r6\n"                                       \
  "vmov q0[3], q0[1], r4, r8\n"                                       \
  "vmov q1[2], q1[0], r3, r7\n"                                       \
  "vmov q1[3], q1[1], r5, r9\n"                                       \
  "vmulh.u32 q0, q0, q2\n"                                            \
  "vmul.i32 " #VTMP ", q1, q2\n"                                      \
  "vmulh.s32 q1, q1, q2\n"                                            \
  "vadd.i32 q2, " #VTMP ", q0\n"                                      \
  "movs r11, #1\n"                                                    \
  "vpt.u32 hi, " #VTMP ", q2\n"                                       \
  "vaddt.i32 q1, q1, r11\n"                                           \
  "vneg.s32 q3, q3\n"                                                 \
  "vadd.i32 q3, q3, r11\n"                                            \
  "vshr.s32 q0, q2, #31\n"                                            \
  "vcmp.i32 ne, q1, q0\n"                                             \
  "vmrs r11, p0\n"                                                    \
  QUADFX_MVE_VTMP_RESTORE_##VTMP                                      \
  "cmp r11, #0\n"                                                     \
  "bne 41f\n"                                                         \
  "vrshl.s32 q2, q2, q3\n"                                            \
  "vqmovnb.s32 q0, q2\n"                                              \
  QUADFX_MVE_YSTORE_##Y                                               \
  "movs r11, #2\n"                                                    \
  "b 42b\n"
// Where the output pointer y lives between passes: Y = MEM, in the frame ([sp, #12]; r2 holds it
// at 42, PASS_END stores it back; the bias pointer in r0), or Y = REG, in r0 (VSTRH.32 takes a
// low register; the int16 asm's LE loop, with the bias pointer in r12; the scalar rows keep both
// in s21, s22, q5, meanwhile).
#define QUADFX_MVE_YSTORE_MEM "ldr r2, [sp, #12]\n" "vstrh.32 q0, [r2], #8\n"
#define QUADFX_MVE_YSTORE_REG "vstrh.32 q0, [r0], #8\n"
#define QUADFX_MVE_YSAVE_MEM ""
#define QUADFX_MVE_YSAVE_REG "vmov s21, r0\n" "vmov s22, r12\n"
#define QUADFX_MVE_YLOAD_MEM "ldr r2, [sp, #12]\n"
#define QUADFX_MVE_YLOAD_REG "vmov r2, s21\n"
#define QUADFX_MVE_YEXIT_MEM ""
#define QUADFX_MVE_YEXIT_REG "mov r0, r2\n" "vmov r12, s22\n"
// The scalar rows use lr: LR_SAVE / LR_RESTORE keep it (the pass count of the int16 asm's LE
// loop) in s20 (q5, callee-saved, so requant_row_c keeps it too).
#define QUADFX_MVE_LR_SAVE_q5 "vmov s20, lr\n"
#define QUADFX_MVE_LR_RESTORE_q5 "vmov lr, s20\n"
#define QUADFX_MVE_LR_SAVE_q7 ""
#define QUADFX_MVE_LR_RESTORE_q7 ""
#define QUADFX_MVE_SCALAR4(VTMP, Y)                                   \
  QUADFX_MVE_WIDE4(VTMP, Y)                                           \
  "41:\n"                                                             \
  QUADFX_MVE_LR_SAVE_##VTMP                                           \
  QUADFX_MVE_YSAVE_##Y                                                \
  "sub r10, r10, #32\n"                                               \
  QUADFX_MVE16_ROW("r2", "r3", "50", "60", "70", "80")                \
  "mov r3, lr\n"                                                      \
  QUADFX_MVE_YLOAD_##Y                                                \
  "strh r3, [r2], #2\n"                                               \
  QUADFX_MVE16_ROW("r4", "r5", "51", "61", "71", "81")                \
  "strh lr, [r2], #2\n"                                               \
  QUADFX_MVE16_ROW("r6", "r7", "52", "62", "72", "82")                \
  "strh lr, [r2], #2\n"                                               \
  QUADFX_MVE16_ROW("r8", "r9", "53", "63", "73", "83")                \
  "strh lr, [r2], #2\n"                                               \
  QUADFX_MVE_LR_RESTORE_##VTMP                                        \
  QUADFX_MVE_YEXIT_##Y                                                \
  "movs r11, #2\n"                                                    \
  "b 42b\n"                                                           \
  QUADFX_MVE16_ROW_SLOW("r2", "r3", "r4", "r5", "50", "60", "70", "80", "90", "94") \
  QUADFX_MVE16_ROW_SLOW("r4", "r5", "r6", "r7", "51", "61", "71", "81", "91", "95") \
  QUADFX_MVE16_ROW_SLOW("r6", "r7", "r8", "r9", "52", "62", "72", "82", "92", "96") \
  QUADFX_MVE16_ROW_SLOW("r8", "r9", "r6", "r7", "53", "63", "73", "83", "93", "97")
// End of a pass: y (r2) saved, back to 1 until y end (PASS_END); or, y in r12, back to 1 while
// LE counts passes left (PASS_END_LE).
#define QUADFX_MVE_PASS_END \
  "ldr r11, [sp, #16]\n"    \
  "cmp r2, r11\n"           \
  "str r2, [sp, #12]\n"     \
  "bne 1b\n"                \
  "b 9f\n"
#define QUADFX_MVE_PASS_END_LE \
  "le lr, 1b\n"                \
  "b 9f\n"
// x of chunk pair k: at a constant offset from r1 (XIMM; the offset counter qfx_xo restarted by
// XIMM_START), or post-incremented (XPOST, rewound after the pass).
#define QUADFX_MVE16_XIMM_START ".set qfx_xo, 0\n"
#define QUADFX_MVE16_XIMM "vldrh.u16 q0, [r1, #qfx_xo]\n.set qfx_xo, qfx_xo + 16\n"
#define QUADFX_MVE16_XPOST "vldrh.u16 q0, [r1], #16\n"
// The tail pair, after the chunk pairs: x's word at r1 + XOFF.
#define QUADFX_MVE16_TAIL0(XOFF) ""
#define QUADFX_MVE16_TAIL2(XOFF)    \
  "ldr lr, [r1" XOFF "]\n"          \
  "vmov r11, s16\n"                 \
  "ldrd r11, r12, [r11, #32]\n"     \
  "smlald r2, r3, r11, lr\n"        \
  "smlald r4, r5, r12, lr\n"        \
  "vmov r11, s24\n"                 \
  "ldrd r11, r12, [r11, #32]\n"     \
  "smlald r6, r7, r11, lr\n"        \
  "smlald r8, r9, r12, lr\n"
// One chunk pair: rows 0 and 2 gather with pre-index writeback by IMM (#32, the next pair; the
// first pair of a pass with ADV32 = #32 + the group stride: the move to the pass's groups folded
// into it), rows 1 and 3 at the same addresses + 8.
// The tail pair in the LE loop (lr, r11, r12 taken): x's pair in lane 0 of q7 (zeros elsewhere,
// set before the loop), the 4 rows' tail words by two gathers predicated to lanes 0 - 1 (VCTP.32
// of r11 = 2; inactive lanes load zero, so nothing past the layer's weights is read), each row
// in lane 0 (VREV64 swaps lanes 0 and 1 for rows 1 and 3) for one VMLALDAVA.
#define QUADFX_MVE16_TAIL2_LE_START \
  "ldr r11, [r1, %[xbytes]]\n"      \
  "vmov.i32 q7, #0\n"               \
  "vmov.32 q7[0], r11\n"            \
  "movs r11, #2\n"
#define QUADFX_MVE16_TAIL2_LE             \
  "vctp.32 r11\n"                         \
  "vpstt\n"                               \
  "vldrwt.u32 q1, [q4, #32]\n"            \
  "vldrwt.u32 q2, [q6, #32]\n"            \
  "vmlaldava.s16 r2, r3, q7, q1\n"        \
  "vrev64.32 q3, q1\n"                    \
  "vmlaldava.s16 r4, r5, q7, q3\n"        \
  "vmlaldava.s16 r6, r7, q7, q2\n"        \
  "vrev64.32 q0, q2\n"                    \
  "vmlaldava.s16 r8, r9, q7, q0\n"
#define QUADFX_MVE16_CHUNK2(XLOAD, IMM)        \
  XLOAD                                        \
  "vldrw.u32 q1, [q4, " IMM "]!\n"             \
  "vmlaldava.s16 r2, r3, q0, q1\n"             \
  "vldrw.u32 q1, [q4, #8]\n"                   \
  "vmlaldava.s16 r4, r5, q0, q1\n"             \
  "vldrw.u32 q1, [q6, " IMM "]!\n"             \
  "vmlaldava.s16 r6, r7, q0, q1\n"             \
  "vldrw.u32 q1, [q6, #8]\n"                   \
  "vmlaldava.s16 r8, r9, q0, q1\n"
// BIAS_LDM: "ldm r0!" (a bias per row) or "ldm r0" (the zero quad); LOOP_START / PASS_END: the
// LE loop ("dls lr, r12" / QUADFX_MVE_PASS_END_LE) or the y end compare ("" / QUADFX_MVE_PASS_END);
// XSTART, XLOAD, XREWIND: the activation addressing above; FIRST: the first pair's writeback,
// "%[adv32]" when it fits the gather's immediate (+-508), so the bases need no VADDs between
// passes, or "#32" and the VADDs (ADVANCE).
#define QUADFX_MVE16_LAYER(BIAS_LDM, LOOP_START, PASS_END, XSTART, XLOAD, XREWIND, TAIL, FIRST, ADVANCE, R11, Y) \
  "push {r7}\n"                                                       \
  "ldm r2, {r6, r7, r8, r9, r10, r11, r12}\n"                         \
  "push {r6, r7, r8, r9, r10, r11, r12}\n"                            \
  "vldrw.u32 q4, [r11]\n"                                             \
  "vldrw.u32 q6, [r11, #32]\n"                                        \
  "subw r0, r0, " FIRST "\n"                                          \
  "vadd.i32 q4, q4, r0\n"                                             \
  "vadd.i32 q6, q6, r0\n"                                             \
  "mov r0, r6\n"                                                      \
  "mov r10, r8\n"                                                     \
  "movs r11, #2\n"                                                    \
  LOOP_START                                                          \
  "1:\n"                                                              \
  BIAS_LDM ", {r2, r3, r4, r5, r6, r7, r8, r9}\n"                     \
  XSTART                                                              \
  QUADFX_MVE16_CHUNK2(XLOAD, FIRST)                                   \
  ".rept %c[pairs] - 1\n" QUADFX_MVE16_CHUNK2(XLOAD, "#32") ".endr\n" \
  TAIL                                                                \
  XREWIND                                                             \
  ADVANCE                                                             \
  QUADFX_MVE_REQUANT4(R11, Y)                                         \
  PASS_END                                                            \
  QUADFX_MVE_SCALAR4(q5, Y)                                           \
  "9:\n"                                                              \
  "add sp, sp, #28\n"                                                 \
  "pop {r7}\n"
#define QUADFX_MVE16_ADVANCE_MEM \
  "movw r12, %[adv]\n"           \
  "vadd.i32 q4, q4, r12\n"       \
  "vadd.i32 q6, q6, r12\n"
#define QUADFX_MVE16_ADVANCE_REG \
  "movw r11, %[adv]\n"           \
  "vadd.i32 q4, q4, r11\n"       \
  "vadd.i32 q6, q6, r11\n"       \
  "movs r11, #2\n"
// The LE loop without the tail pair keeps the advance in every lane of q7 (set before the loop).
#define QUADFX_MVE16_ADVANCE_Q7 \
  "vadd.i32 q4, q4, q7\n"       \
  "vadd.i32 q6, q6, q7\n"

// The int8 layer in one asm call (even chunk count, In % 4 == 0, the whole groups): one group
// (4 rows) per pass, per chunk pair one activation vector and per row one byte gather of its 8
// weights sign-extended to int16 (VLDRB.S16 [r0, qN], byte offsets q4 - q7 from the pass's
// base r0), one VMLALDAVA, one ADD of r0: 10 instructions per 32 MACs (the int64 sum is exact
// as the int16 one). Biases by one LDM, requantisation as the int16 layer's. Registers: w r0,
// x r1, accumulators r2 - r9, requant r10, scratch r11, r12, lr; frame as Mve16Frame.
#define QUADFX_MVE8_CHUNK2                     \
  "vldrh.u16 q0, [r1], #16\n"                  \
  "vldrb.s16 q1, [r0, q4]\n"                   \
  "vmlaldava.s16 r2, r3, q0, q1\n"             \
  "vldrb.s16 q1, [r0, q5]\n"                   \
  "vmlaldava.s16 r4, r5, q0, q1\n"             \
  "vldrb.s16 q1, [r0, q6]\n"                   \
  "vmlaldava.s16 r6, r7, q0, q1\n"             \
  "vldrb.s16 q1, [r0, q7]\n"                   \
  "vmlaldava.s16 r8, r9, q0, q1\n"             \
  "add r0, r0, #32\n"
#define QUADFX_MVE8_LAYER                                             \
  "push {r7}\n"                                                       \
  "ldm r2, {r6, r7, r8, r9, r10, r11, r12}\n"                         \
  "push {r6, r7, r8, r9, r10, r11, r12}\n"                            \
  "vldrh.u16 q4, [r11]\n"                                             \
  "vldrh.u16 q5, [r11, #16]\n"                                        \
  "vldrh.u16 q6, [r11, #32]\n"                                        \
  "vldrh.u16 q7, [r11, #48]\n"                                        \
  "mov r10, r8\n"                                                     \
  "1:\n"                                                              \
  "ldrd r11, r12, [sp]\n"                                             \
  "ldm r11, {r2, r3, r4, r5, r6, r7, r8, r9}\n"                       \
  "add r11, r11, r12\n"                                               \
  "str r11, [sp]\n"                                                   \
  ".rept %c[pairs]\n" QUADFX_MVE8_CHUNK2 ".endr\n"                    \
  "subw r1, r1, %[xbytes]\n"                                          \
  QUADFX_MVE_REQUANT4("movs r11, #2\n", MEM)                          \
  QUADFX_MVE_PASS_END                                                 \
  QUADFX_MVE_SCALAR4(q7, MEM)                                         \
  "9:\n"                                                              \
  "add sp, sp, #28\n"                                                 \
  "pop {r7}\n"

/// What the MVE layer asm reads (the order is the asm's).
struct alignas(8) Mve16Frame {
  const std::int64_t* bias;  // 4 int64 per pass, or a zero quad with stride 0
  std::int32_t bias_stride;  // bytes: 32, or 0
  const Requant* rq;
  q15_t* y;
  q15_t* y_end;              // y + 4 * passes (passes >= 1)
  const void* offsets;       // the gather offsets of rows 0 - 3 of a pass (Mve16Offsets / Mve8Offsets)
  std::int32_t passes;       // (y end - y) / 4 rows: the int16 asm's LE count
};

alignas(8) inline constexpr std::int64_t kZeroBiasQuad[4] = {0, 0, 0, 0};

/// int16 weights: the byte offsets of the 4 words each of rows 0 - 3 of a pass over a chunk
/// pair (the two groups GS halfwords apart): row r%2 of its group at 8 (r%2) + {0, 4, 16, 20}.
template <std::size_t GS>
struct Mve16Offsets {
  alignas(16) std::uint32_t v[16];
};
template <std::size_t GS>
constexpr Mve16Offsets<GS> make_mve16_offsets() noexcept {
  Mve16Offsets<GS> o{};
  constexpr std::uint32_t kWord[4] = {0, 4, 16, 20};
  for (int r = 0; r < 4; ++r) {
    for (int k = 0; k < 4; ++k) {
      o.v[4 * r + k] = static_cast<std::uint32_t>((r >= 2 ? 2 * GS : 0) + 8u * static_cast<std::size_t>(r % 2)) + kWord[k];
    }
  }
  return o;
}
template <std::size_t GS>
inline constexpr Mve16Offsets<GS> kMve16Offsets = make_mve16_offsets<GS>();

/// int8 weights: the byte offsets (16-bit lanes) of rows 0 - 3 of a group over a chunk pair.
struct Mve8Offsets {
  alignas(16) std::uint16_t v[32];
};
constexpr Mve8Offsets make_mve8_offsets() noexcept {
  Mve8Offsets o{};
  for (int r = 0; r < 4; ++r) {
    for (int k = 0; k < 4; ++k) {
      const int slot = PackTraits<std::int8_t>::slot(k);
      o.v[8 * r + k] = static_cast<std::uint16_t>(4 * r + slot);
      o.v[8 * r + 4 + k] = static_cast<std::uint16_t>(16 + 4 * r + slot);
    }
  }
  return o;
}
inline constexpr Mve8Offsets kMve8Offsets = make_mve8_offsets();

#define QUADFX_MVE_CLOBBERS                                                                                    \
  "r3", "r4", "r5", "r6", "r8", "r9", "r10", "r11", "r12", "lr", "memory", "cc", "d0", "d1", "d2", "d3", "d4", \
      "d5", "d6", "d7", "d8", "d9", "d10", "d11", "d12", "d13", "d14", "d15"

/// The int16 layer asm for N chunks, In % 4 == T, group stride GS; Bias: the rows have biases
/// (LDM with writeback) or start from the zero quad.
template <int N, int T, std::size_t GS, bool Bias>
__attribute__((noinline, noclone)) inline void mve16_rows(const std::int16_t* w, const q15_t* x,
                                                          const Mve16Frame* f) noexcept {
  static_assert(N >= 2 && N % 2 == 0 && (T == 0 || T == 2), "mve16_rows: an even chunk count, In % 4 in {0, 2}");
  static_assert(4 * GS + 8 <= 65535 && 16 * (N / 2) <= 4095, "mve16_rows: the advance and the x rewind as immediates");
  // x at constant offsets while they fit VLDRH's immediate (+-254 bytes: up to 16 pairs); the LE
  // loop when the pass is within LE's reach (4094 bytes back).
  constexpr bool kXImm = N / 2 <= 16;
  constexpr bool kLe = N <= 64;
  constexpr bool kFoldAdvance = 2 * GS + 2 * T * 2 + 32 <= 508;  // the first gather's immediate
  register const std::int16_t* pw __asm__("r0") = w;
  register const q15_t* px __asm__("r1") = x;
  register const Mve16Frame* pf __asm__("r2") = f;
#define QUADFX_MVE16_OPERANDS                                                        \
  : "+r"(pw), "+r"(px), "+r"(pf)                                                     \
  : [pairs] "i"(N / 2), [xbytes] "i"(16 * (N / 2)), [adv] "i"(2 * GS + 2 * T * 2), \
    [adv32] "i"(2 * GS + 2 * T * 2 + 32), [slow] "i"(&requant_row_c)                 \
  : QUADFX_MVE_CLOBBERS
#define QUADFX_MVE16_ASM(BIAS, LOOP, END, XS, XL, XR, TAIL, FIRST, ADVANCE)                                  \
  __asm__ volatile(QUADFX_MVE16_LAYER(BIAS, LOOP, END, XS, XL, XR, TAIL, FIRST, ADVANCE, QUADFX_MVE16_R11, \
                                      QUADFX_MVE16_Y) QUADFX_MVE16_OPERANDS)
#define QUADFX_MVE16_ASM_ADV(...)                                                        \
  if constexpr (kFoldAdvance) QUADFX_MVE16_ASM(__VA_ARGS__, "%[adv32]", "");               \
  else QUADFX_MVE16_ASM(__VA_ARGS__, "#32", QUADFX_MVE16_ADVANCE)
#define QUADFX_MVE16_ASM_BIAS(...)                                                  \
  if constexpr (Bias) { QUADFX_MVE16_ASM_ADV("ldm " QUADFX_MVE16_BREG "!", __VA_ARGS__); } \
  else { QUADFX_MVE16_ASM_ADV("ldm " QUADFX_MVE16_BREG, __VA_ARGS__); }
#define QUADFX_MVE16_LE \
  "dls lr, r12\nmov r12, r0\nmov r0, r9\nmovw r11, %[adv]\nvdup.32 q7, r11\nmovs r11, #2\n", QUADFX_MVE_PASS_END_LE
#define QUADFX_MVE16_LE2 "dls lr, r12\nmov r12, r0\nmov r0, r9\n" QUADFX_MVE16_TAIL2_LE_START, QUADFX_MVE_PASS_END_LE
#define QUADFX_MVE16_CMP "", QUADFX_MVE_PASS_END
#define QUADFX_MVE16_XI QUADFX_MVE16_XIMM_START, QUADFX_MVE16_XIMM, ""
#define QUADFX_MVE16_XP "", QUADFX_MVE16_XPOST, "subw r1, r1, %[xbytes]\n"
  // The LE loop (at most 64 chunks): y in r0, the bias pointer in r12 and r11 = 2
  // kept between passes (VMINV's start). Otherwise y in the frame, the bias pointer in r0 and r11
  // set every pass.
  if constexpr (kLe) {
#define QUADFX_MVE16_R11 ""
#define QUADFX_MVE16_Y REG
#define QUADFX_MVE16_BREG "r12"
    if constexpr (T == 0) {
#define QUADFX_MVE16_ADVANCE QUADFX_MVE16_ADVANCE_Q7
      if constexpr (kXImm) {
        QUADFX_MVE16_ASM_BIAS(QUADFX_MVE16_LE, QUADFX_MVE16_XI, QUADFX_MVE16_TAIL0(""));
      } else {
        QUADFX_MVE16_ASM_BIAS(QUADFX_MVE16_LE, QUADFX_MVE16_XP, QUADFX_MVE16_TAIL0(""));
      }
#undef QUADFX_MVE16_ADVANCE
    } else {
#define QUADFX_MVE16_ADVANCE QUADFX_MVE16_ADVANCE_REG  // q7 holds x's tail pair
      if constexpr (kXImm) {
        QUADFX_MVE16_ASM_BIAS(QUADFX_MVE16_LE2, QUADFX_MVE16_XI, QUADFX_MVE16_TAIL2_LE);
      } else {
        QUADFX_MVE16_ASM_BIAS(QUADFX_MVE16_LE2, QUADFX_MVE16_XP, QUADFX_MVE16_TAIL2_LE);
      }
#undef QUADFX_MVE16_ADVANCE
    }
#undef QUADFX_MVE16_BREG
#undef QUADFX_MVE16_Y
#undef QUADFX_MVE16_R11
  } else {
#define QUADFX_MVE16_R11 "movs r11, #2\n"
#define QUADFX_MVE16_Y MEM
#define QUADFX_MVE16_BREG "r0"
#define QUADFX_MVE16_ADVANCE QUADFX_MVE16_ADVANCE_MEM
    if constexpr (T == 0) {
      QUADFX_MVE16_ASM_BIAS(QUADFX_MVE16_CMP, QUADFX_MVE16_XP, QUADFX_MVE16_TAIL0(""));
    } else {
      QUADFX_MVE16_ASM_BIAS(QUADFX_MVE16_CMP, QUADFX_MVE16_XP, QUADFX_MVE16_TAIL2(""));
    }
#undef QUADFX_MVE16_BREG
#undef QUADFX_MVE16_ADVANCE
#undef QUADFX_MVE16_Y
#undef QUADFX_MVE16_R11
  }
#undef QUADFX_MVE16_XP
#undef QUADFX_MVE16_XI
#undef QUADFX_MVE16_CMP
#undef QUADFX_MVE16_LE2
#undef QUADFX_MVE16_LE
#undef QUADFX_MVE16_ASM_BIAS
#undef QUADFX_MVE16_ASM_ADV
#undef QUADFX_MVE16_ASM
#undef QUADFX_MVE16_OPERANDS
}

template <int N>
__attribute__((noinline, noclone)) inline void mve8_rows(const std::int8_t* w, const q15_t* x,
                                                         const Mve16Frame* f) noexcept {
  static_assert(N >= 2 && N % 2 == 0 && 16 * (N / 2) <= 4095, "mve8_rows: an even chunk count");
  register const std::int8_t* pw __asm__("r0") = w;
  register const q15_t* px __asm__("r1") = x;
  register const Mve16Frame* pf __asm__("r2") = f;
  __asm__ volatile(QUADFX_MVE8_LAYER
                   : "+r"(pw), "+r"(px), "+r"(pf)
                   : [pairs] "i"(N / 2), [xbytes] "i"(16 * (N / 2)), [slow] "i"(&requant_row_c)
                   : QUADFX_MVE_CLOBBERS);
}

}  // namespace detail

template <int In, int Out, typename WeightT>
inline void Dense<In, Out, WeightT>::forward_mve(const Params& p, const q15_t* in, q15_t* out) noexcept {
  constexpr int kPasses = Out / 4;
  const bool has_bias = p.bias != nullptr;
  if constexpr (std::is_same_v<WeightT, std::int16_t> && kChunks >= 2 && kChunks % 2 == 0 &&
                (kTail == 0 || kTail == 2) && Out >= 4 && 4 * kGroupStride + 8 <= 65535) {
    if ((reinterpret_cast<std::uintptr_t>(in) & 3u) != 0) {  // the tail's ldr needs a word-aligned x
      forward_mve_unaligned(p, in, out);
      return;
    }
    const detail::Mve16Frame f{has_bias ? p.bias : detail::kZeroBiasQuad, has_bias ? 32 : 0, p.requant, out,
                               out + 4 * kPasses, detail::kMve16Offsets<kGroupStride>.v, kPasses};
    if (has_bias) detail::mve16_rows<kChunks, kTail, kGroupStride, true>(p.weights, in, &f);
    else detail::mve16_rows<kChunks, kTail, kGroupStride, false>(p.weights, in, &f);
    if constexpr (Out % 4 != 0) dense16_from<-1>(p, in, out, 2 * kPasses);  // the last 1 - 3 rows: DSP asm
  } else if constexpr (std::is_same_v<WeightT, std::int8_t> && kChunks >= 2 && kChunks % 2 == 0 && kTail == 0 &&
                       Out >= 4) {
    const detail::Mve16Frame f{has_bias ? p.bias : detail::kZeroBiasQuad, has_bias ? 32 : 0, p.requant, out,
                               out + 4 * kPasses, detail::kMve8Offsets.v, kPasses};
    detail::mve8_rows<kChunks>(p.weights, in, &f);
    if constexpr (Out % 4 != 0) forward_mve_intrinsics(p, in, out, kPasses);  // the last group's 1 - 3 rows
  } else {
    forward_mve_intrinsics(p, in, out, 0);
  }
}

template <int In, int Out, typename WeightT>
inline void Dense<In, Out, WeightT>::forward_mve_unaligned(const Params& p, const q15_t* in, q15_t* out) noexcept {
  alignas(8) q15_t aligned[In];
  for (int i = 0; i < In; ++i) aligned[i] = in[i];
  forward_mve(p, aligned, out);
}

template <int In, int Out, typename WeightT>
inline void Dense<In, Out, WeightT>::forward_mve_intrinsics(const Params& p, const q15_t* in, q15_t* out,
                                                             int first_pass) noexcept {
  // Rows per pass: two int16 groups, or one int8 group; 4 either way.
  constexpr int kGroupsPerPass = std::is_same_v<WeightT, std::int16_t> ? 2 : 1;
  constexpr int kPassRows = kGroupsPerPass * kRows;  // 4
  constexpr int kChunkPairs = kChunks / 2;
  constexpr bool kOddChunk = (kChunks % 2) != 0;
  constexpr std::size_t kPairStride = 2u * kRows * kChunk;  // weights per chunk pair and group
  uint16x8_t off[kRows];
  uint16x8_t off1[kRows];  // an odd last chunk
  for (int r = 0; r < kRows; ++r) {
    off[r] = detail::mve_row_offsets<WeightT>(r, false);
    off1[r] = detail::mve_row_offsets<WeightT>(r, true);
  }
  constexpr int kPasses = (kGroups + kGroupsPerPass - 1) / kGroupsPerPass;
  // A layer of one group (Out <= kRows, e.g. a 64x1 head): only its real rows are summed (the
  // padding rows' accumulators keep their zero start and are not stored).
  constexpr int kLiveRows = kGroups == 1 ? Out : kRows;
  for (int pass = first_pass; pass < kPasses; ++pass) {
    const int g0 = pass * kGroupsPerPass;
    const int groups = (kGroups - g0 < kGroupsPerPass) ? kGroups - g0 : kGroupsPerPass;
    alignas(8) std::int64_t acc[kPassRows];
    start_accumulators(p, g0 * kRows, kPassRows, acc);
    const WeightT* w0 = p.weights + static_cast<std::size_t>(g0) * kGroupStride;
    const WeightT* w1 = groups > 1 ? w0 + kGroupStride : w0;  // a missing second group re-reads the first
    std::int64_t a[kPassRows];
    for (int r = 0; r < kPassRows; ++r) a[r] = acc[r];
    const q15_t* x = in;
#pragma GCC unroll 8
    for (int k = 0; k < kChunkPairs; ++k) {
      const int16x8_t xv = vld1q_s16(x);
      for (int r = 0; r < kRows; ++r)
        if (kLiveRows > r) a[r] = vmlaldavaq_s16(a[r], xv, detail::mve_gather(w0, off[r]));
      if constexpr (kGroupsPerPass > 1 && kGroups > 1) {
        for (int r = 0; r < kRows; ++r)
          a[kRows + r] = vmlaldavaq_s16(a[kRows + r], xv, detail::mve_gather(w1, off[r]));
        w1 += kPairStride;
      }
      w0 += kPairStride;
      x += 8;
    }
    if constexpr (kOddChunk) {
      const int16x8_t xv = vldrhq_z_s16(x, vctp16q(4));
      for (int r = 0; r < kRows; ++r)
        if (kLiveRows > r) a[r] = vmlaldavaq_s16(a[r], xv, detail::mve_gather(w0, off1[r]));
      if constexpr (kGroupsPerPass > 1 && kGroups > 1) {
        for (int r = 0; r < kRows; ++r)
          a[kRows + r] = vmlaldavaq_s16(a[kRows + r], xv, detail::mve_gather(w1, off1[r]));
        w1 += kPairStride / 2;
      }
      w0 += kPairStride / 2;
    }
    for (int r = 0; r < kPassRows; ++r) acc[r] = a[r];
    for (int gi = 0; gi < groups; ++gi) {
      accumulate_tail(gi == 0 ? w0 : w1, in, acc + gi * kRows);
    }
    requantize_rows(p, g0 * kRows, groups * kRows, acc, out);
  }
}

}  // namespace quadfx::kern

#endif  // QUADFX_KERNELS_MVE
