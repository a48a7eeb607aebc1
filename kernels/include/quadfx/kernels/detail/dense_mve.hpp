// Armv8.1-M MVE (Helium) path of Dense::forward (included by dense.hpp; do not include alone).
// Same exact integer sums as forward_portable(), so the outputs are bit-identical.
//
// It reads the packed layout the DSP path reads (dense.hpp), so the generated weights are the
// same for every target. One VMLALDAVA.S16 adds the 8 products of two int16 vectors to a
// 64-bit accumulator (exact: 8 products of at most 2^30). The 8 weights of one row over two
// consecutive chunks (inputs 8k .. 8k+7) are not contiguous in the packed layout, so they are
// fetched with one gather load of constant offsets:
//   int16 weights (2 rows per group, chunk c = 8 halfwords: row 0's 4, row 1's 4):
//       row r, chunks 2k, 2k+1: halfwords 16k + {4r .. 4r+3, 8+4r .. 8+4r+3}  (VLDRH gather)
//   int8 weights (4 rows per group, chunk c = 16 bytes: row r's word W0 W2 W1 W3 at 4r):
//       row r, chunks 2k, 2k+1: bytes 32k + {4r, 4r+2, 4r+1, 4r+3, 16 + the same}, sign-
//       extended to int16 by the gather (VLDRB.S16)
// int16: two groups (4 rows) per pass share the activation vector: 1 + 4 x (gather, VMLALDAVA)
// = 9 instructions per 32 MACs in the loop body; int8: one group (4 rows), the same count.
// An odd last chunk loads 4 activations (the other lanes zero) and the same gathers (their
// lanes 4..7 read the chunk's own weights again, multiplied by zero). The In % 4 tail inputs,
// the accumulator start and the requantisation are shared with the DSP path (dense.hpp,
// detail/dense_dsp.hpp).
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

}  // namespace detail

template <int In, int Out, typename WeightT>
inline void Dense<In, Out, WeightT>::forward_mve(const Params& p, const q15_t* in, q15_t* out) noexcept {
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
  for (int pass = 0; pass < kPasses; ++pass) {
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
      for (int r = 0; r < kRows; ++r) a[r] = vmlaldavaq_s16(a[r], xv, detail::mve_gather(w0, off[r]));
      if constexpr (kGroupsPerPass > 1) {
        for (int r = 0; r < kRows; ++r)
          a[kRows + r] = vmlaldavaq_s16(a[kRows + r], xv, detail::mve_gather(w1, off[r]));
        w1 += kPairStride;
      }
      w0 += kPairStride;
      x += 8;
    }
    if constexpr (kOddChunk) {
      const int16x8_t xv = vldrhq_z_s16(x, vctp16q(4));
      for (int r = 0; r < kRows; ++r) a[r] = vmlaldavaq_s16(a[r], xv, detail::mve_gather(w0, off1[r]));
      if constexpr (kGroupsPerPass > 1) {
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
