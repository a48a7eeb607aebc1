// Dense (fully connected) layer: int16 activations, int8 or int16 weights, per-output-channel
// requantisation.
//
// Maths, for each output row o (0 <= o < Out):
//     acc_o  = bias[o] + sum_{i < In} W[o][i] * in[i]             (exact integer sum)
//     out[o] = requantize(acc_o, requant[o])                       (qformat.hpp)
// bias is int64 at the accumulator scale (scale_in * scale_w[o]) and is the accumulator's start
// value; bias == nullptr means 0. Contract: |bias[o]| <= 2^62 (kMaxBias), so bias + the sum (at most
// In * 2^30 in magnitude) stays far inside int64 and requantize() gets |acc| < 2^63.
// Accumulation is exact: int16 weights accumulate in int64 (SMLALD on the DSP path); int8
// weights sum in int32 over blocks of at most 256 inputs (|sum| <= 256 * 128 * 32768 = 2^30
// < 2^31, so no block can overflow; SMLAD on the DSP path), each block folded into int64.
// Both paths compute the same exact sum, so they give bit-identical outputs; the tests check it.
//
// Packed weight layout (made by pack_weights() offline, read by forward()):
//   rows are taken kRows at a time ("groups"; the last group is padded with zero rows),
//   inputs kChunk = 4 at a time ("chunks"; In % 4 leftover inputs form the "tail").
//   group g = rows [g*kRows, g*kRows + kRows):
//     for chunk c in [0, In/4):  for r in [0, kRows):  4 weights of row r, inputs 4c..4c+3
//         int16: in order  W[4c], W[4c+1], W[4c+2], W[4c+3]   (two words: pairs for SMLALD)
//         int8:  in order  W[4c], W[4c+2], W[4c+1], W[4c+3]   (one word: SXTB16 of it gives
//                (W[4c], W[4c+1]), SXTB16 of it rotated by 8 gives (W[4c+2], W[4c+3]))
//     then the tail: for r in [0, kRows): W[r][4*(In/4) + t] for t < In % 4,
//     zero-padded so every group is a whole number of 32-bit words.
//   kRows = 2 for int16 weights, 4 for int8 weights.
// Alignment: the packed weights must be 4-byte aligned (the DSP path loads words and
// doublewords; codegen emits them alignas(8)). `in` should be 4-byte aligned; a 2-byte-aligned
// input works but the DSP path first copies it to an aligned stack buffer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "quadfx/kernels/activations.hpp"
#include "quadfx/kernels/qformat.hpp"

#if defined(__ARM_FEATURE_DSP) && __ARM_FEATURE_DSP && !defined(QUADFX_KERNELS_PORTABLE)
#include <arm_acle.h>
#define QUADFX_KERNELS_DSP 1
#else
#define QUADFX_KERNELS_DSP 0
#endif
// Helium (MVE, integer) on Armv8.1-M: the MVE path of forward() (detail/dense_mve.hpp), beside
// the DSP path it shares the requantisation with. QUADFX_KERNELS_NO_MVE keeps the DSP path.
#if QUADFX_KERNELS_DSP && defined(__ARM_FEATURE_MVE) && (__ARM_FEATURE_MVE & 1) && !defined(QUADFX_KERNELS_NO_MVE)
#include <arm_mve.h>
#define QUADFX_KERNELS_MVE 1
#else
#define QUADFX_KERNELS_MVE 0
#endif

namespace quadfx::kern {

namespace detail {
template <typename WeightT>
struct PackTraits;
template <>
struct PackTraits<std::int16_t> {
  static constexpr int kRows = 2;
  // position in the packed chunk of input k (0..3) of the chunk
  static constexpr int slot(int k) noexcept { return k; }
};
template <>
struct PackTraits<std::int8_t> {
  static constexpr int kRows = 4;
  static constexpr int slot(int k) noexcept { return k == 1 ? 2 : (k == 2 ? 1 : k); }
};

/// Loads a 32-bit word from a 4-byte-aligned address without aliasing trouble.
inline std::uint32_t load_word(const void* p) noexcept {
  std::uint32_t v;
  __builtin_memcpy(&v, __builtin_assume_aligned(p, 4), sizeof v);
  return v;
}
}  // namespace detail

template <int In, int Out, typename WeightT>
struct Dense {
  static_assert(std::is_same_v<WeightT, std::int8_t> || std::is_same_v<WeightT, std::int16_t>,
                "Dense weights are int8_t or int16_t");
  static_assert(In > 0 && Out > 0, "Dense sizes must be positive");

  using Weight = WeightT;
  static constexpr int kIn = In;
  static constexpr int kOut = Out;
  static constexpr int kRows = detail::PackTraits<WeightT>::kRows;
  static constexpr int kChunk = 4;
  static constexpr int kChunks = In / kChunk;
  static constexpr int kTail = In % kChunk;
  static constexpr int kGroups = (Out + kRows - 1) / kRows;
  static constexpr int kWeightsPerWord = 4 / static_cast<int>(sizeof(WeightT));
  static constexpr int kTailPadded =
      ((kRows * kTail + kWeightsPerWord - 1) / kWeightsPerWord) * kWeightsPerWord;
  static constexpr std::size_t kGroupStride =
      static_cast<std::size_t>(kChunks) * kRows * kChunk + static_cast<std::size_t>(kTailPadded);
  /// Number of packed weights (including zero padding).
  static constexpr std::size_t kPackedWeights = kGroupStride * static_cast<std::size_t>(kGroups);
  static constexpr std::size_t kMacs = static_cast<std::size_t>(In) * Out;
  /// Largest |bias| the contract allows (2^62).
  static constexpr std::int64_t kMaxBias = std::int64_t{1} << 62;

  /// The bias's storage type (at the accumulator scale): 64 bits, so that no bias a trained
  /// model has limits its format (|b| <= kMaxBias). start_accumulators() is the one place that
  /// reads it: every path starts its int64 accumulators there.
  using Bias = std::int64_t;

  struct Params {
    const WeightT* weights;  // packed, kPackedWeights entries, 4-byte aligned
    const Bias* bias;          // Out entries at accumulator scale, or nullptr
    const Requant* requant;    // Out entries
  };

  /// acc[r] = the accumulator start of row o0 + r (its bias, 0 without one, 0 for padding rows
  /// o >= Out), r < n.
  static void start_accumulators(const Params& p, int o0, int n, std::int64_t* acc) noexcept {
    for (int r = 0; r < n; ++r) {
      const int o = o0 + r;
      acc[r] = (p.bias != nullptr && o < Out) ? static_cast<std::int64_t>(p.bias[o]) : 0;
    }
  }

  /// out[o0 + r] = requantize(acc[r], requant[o0 + r]) for r < n and o0 + r < Out, as forward()
  /// does it (the DSP path's asm fast rows, or C).
  static void requantize_rows(const Params& p, int o0, int n, const std::int64_t* acc, q15_t* out) noexcept;

  /// Offline: reorder row-major weights W[Out][In] into the packed layout above.
  static constexpr void pack_weights(const WeightT* row_major, WeightT* packed) noexcept {
    for (std::size_t i = 0; i < kPackedWeights; ++i) packed[i] = WeightT{0};
    for (int g = 0; g < kGroups; ++g) {
      WeightT* grp = packed + static_cast<std::size_t>(g) * kGroupStride;
      for (int r = 0; r < kRows; ++r) {
        const int o = g * kRows + r;
        if (o >= Out) continue;
        const WeightT* row = row_major + static_cast<std::size_t>(o) * In;
        for (int c = 0; c < kChunks; ++c) {
          for (int k = 0; k < kChunk; ++k) {
            grp[(static_cast<std::size_t>(c) * kRows + r) * kChunk +
                detail::PackTraits<WeightT>::slot(k)] = row[c * kChunk + k];
          }
        }
        for (int t = 0; t < kTail; ++t) {
          grp[static_cast<std::size_t>(kChunks) * kRows * kChunk + static_cast<std::size_t>(r) * kTail + t] =
              row[kChunks * kChunk + t];
        }
      }
    }
  }

  /// Offline/test: the row-major weight W[o][i] read back from the packed layout.
  static constexpr WeightT packed_at(const WeightT* packed, int o, int i) noexcept {
    const int g = o / kRows, r = o % kRows;
    const WeightT* grp = packed + static_cast<std::size_t>(g) * kGroupStride;
    if (i < kChunks * kChunk) {
      const int c = i / kChunk, k = i % kChunk;
      return grp[(static_cast<std::size_t>(c) * kRows + r) * kChunk +
                 detail::PackTraits<WeightT>::slot(k)];
    }
    return grp[static_cast<std::size_t>(kChunks) * kRows * kChunk + static_cast<std::size_t>(r) * kTail +
               (i - kChunks * kChunk)];
  }

  /// out[o] = requantize(bias[o] + sum_i W[o][i] in[i], requant[o]) for o < Out.
  /// in: In values (4-byte aligned for speed), out: Out values (must not alias in).
  static void forward(const Params& p, const q15_t* in, q15_t* out) noexcept {
#if QUADFX_KERNELS_MVE
    forward_mve(p, in, out);
#elif QUADFX_KERNELS_DSP
    forward_dsp(p, in, out);
#else
    forward_portable(p, in, out);
#endif
  }

  /// out = the outputs of forward() through activate<A, FracBits> (activations.hpp), the same
  /// integers; the DSP path (not the MVE one) fuses an ELU with FracBits >= 6 into the int16
  /// layer's requantisation, so the outputs are stored once.
  template <Act A, int FracBits>
  static void forward_act(const Params& p, const q15_t* in, q15_t* out) noexcept {
#if QUADFX_KERNELS_DSP && !QUADFX_KERNELS_MVE
    if constexpr (A == Act::Elu && FracBits >= 6 && std::is_same_v<WeightT, std::int16_t>) {
      forward_dsp_elu<FracBits>(p, in, out);
      return;
    }
#endif
    forward(p, in, out);
    if constexpr (A != Act::None) activate<A, FracBits>(out, Out);
  }

  /// The portable path (always available; the DSP path must match it bit for bit).
  static void forward_portable(const Params& p, const q15_t* in, q15_t* out) noexcept {
    const WeightT* w = p.weights;
    for (int g = 0; g < kGroups; ++g) {
      std::int64_t acc[kRows];
      start_accumulators(p, g * kRows, kRows, acc);
      if constexpr (std::is_same_v<WeightT, std::int16_t>) {
        for (int c = 0; c < kChunks; ++c) {
          const q15_t* x = in + c * kChunk;
          for (int r = 0; r < kRows; ++r) {
            std::int64_t a = acc[r];
            for (int k = 0; k < kChunk; ++k) {
              a += static_cast<std::int32_t>(w[detail::PackTraits<WeightT>::slot(k)]) *
                   static_cast<std::int32_t>(x[k]);
            }
            acc[r] = a;
            w += kChunk;
          }
        }
      } else {
        // int8: exact int32 partial sums over blocks of <= 64 chunks (|sum| <= 2^30), as on
        // the DSP path; lets the host compiler vectorise.
        for (int c0 = 0; c0 < kChunks; c0 += 64) {
          const int c1 = (kChunks - c0 > 64) ? c0 + 64 : kChunks;
          std::int32_t s[kRows] = {};
          for (int c = c0; c < c1; ++c) {
            const q15_t* x = in + c * kChunk;
            for (int r = 0; r < kRows; ++r) {
              std::int32_t a = s[r];
              for (int k = 0; k < kChunk; ++k) {
                a += static_cast<std::int32_t>(w[detail::PackTraits<WeightT>::slot(k)]) *
                     static_cast<std::int32_t>(x[k]);
              }
              s[r] = a;
              w += kChunk;
            }
          }
          for (int r = 0; r < kRows; ++r) acc[r] += s[r];
        }
      }
      accumulate_tail(w, in, acc);
      w += kTailPadded;
      store_rows(p, g * kRows, kRows, acc, out);
    }
  }

#if QUADFX_KERNELS_DSP
  static void forward_dsp(const Params& p, const q15_t* in, q15_t* out) noexcept;
  /// forward_dsp with elu_q<EluFrac> on each output (EluFrac in [6, 15], int16 weights), or
  /// without (EluFrac = -1).
  template <int EluFrac>
  static void forward_dsp_elu(const Params& p, const q15_t* in, q15_t* out) noexcept;
  /// The int16 DSP asm on the rows from 2 * first_pair on (in 4-byte aligned).
  template <int EluFrac>
  static void dense16_from(const Params& p, const q15_t* in, q15_t* out, int first_pair) noexcept;
#endif
#if QUADFX_KERNELS_MVE
  /// The MVE path (in: 2-byte aligned is enough; the loads are halfword vectors). Not inlined:
  /// one copy per layer type (flash, and the same code at every call site).
  __attribute__((noinline)) static void forward_mve(const Params& p, const q15_t* in, q15_t* out) noexcept;
  /// The MVE path's intrinsics loop (the shapes the layer asm does not cover), from pass
  /// first_pass on (4 rows per pass).
  static void forward_mve_intrinsics(const Params& p, const q15_t* in, q15_t* out, int first_pass) noexcept;
  /// forward_mve on a copy of an input that is only 2-byte aligned (its own frame, so the
  /// aligned call's stack carries no copy buffer).
  __attribute__((noinline)) static void forward_mve_unaligned(const Params& p, const q15_t* in, q15_t* out) noexcept;
#endif

 private:
  static void accumulate_tail(const WeightT* w, const q15_t* in, std::int64_t* acc) noexcept {
    if constexpr (kTail > 0) {
      const q15_t* x = in + kChunks * kChunk;
      for (int r = 0; r < kRows; ++r) {
        for (int t = 0; t < kTail; ++t) {
          acc[r] += static_cast<std::int32_t>(w[r * kTail + t]) * static_cast<std::int32_t>(x[t]);
        }
      }
    } else {
      (void)w;
      (void)in;
      (void)acc;
    }
  }

  /// out[o0 + r] = requantize(acc[r], requant[o0 + r]) for r < n and o0 + r < Out (C).
  static void store_rows(const Params& p, int o0, int n, const std::int64_t* acc, q15_t* out) noexcept {
    const int rows = (o0 + n < Out) ? n : Out - o0;
    const Requant* rq = p.requant + o0;
    q15_t* y = out + o0;
    for (int r = 0; r < rows; ++r) y[r] = requantize(acc[r], rq[r]);
  }
};

#if !QUADFX_KERNELS_DSP
template <int In, int Out, typename WeightT>
inline void Dense<In, Out, WeightT>::requantize_rows(const Params& p, int o0, int n, const std::int64_t* acc,
                                                     q15_t* out) noexcept {
  store_rows(p, o0, n, acc, out);
}
#endif

}  // namespace quadfx::kern

#include "quadfx/kernels/detail/dense_dsp.hpp"
#include "quadfx/kernels/detail/dense_mve.hpp"
