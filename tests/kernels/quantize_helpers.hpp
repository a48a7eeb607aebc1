// Test helpers: quantise a float layer the way codegen does (per-output-channel symmetric
// weights, bias at the accumulator scale, requant to the output format), so the tests can
// compare the integer kernels with the float references. Host only (std::vector is fine here).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "quadfx/kernels/dense.hpp"
#include "quadfx/kernels/qformat.hpp"

namespace quadfx_test {

template <typename WeightT>
constexpr int kWeightMax = sizeof(WeightT) == 1 ? 127 : 32767;

/// A float Dense layer [Out][In] + bias, quantised for Dense<In, Out, WeightT>.
template <int In, int Out, typename WeightT>
struct QuantDense {
  using D = quadfx::kern::Dense<In, Out, WeightT>;
  std::vector<float> w, b;             // float weights, bias
  std::vector<WeightT> wq, packed;     // quantised row-major, packed
  std::vector<float> w_scale;          // per output channel
  std::vector<std::int64_t> bq;
  std::vector<quadfx::kern::Requant> rq;
  double in_scale = 0, out_scale = 0;

  void quantize(double in_scale_, double out_scale_) {
    in_scale = in_scale_;
    out_scale = out_scale_;
    wq.assign(static_cast<std::size_t>(In) * Out, 0);
    w_scale.assign(Out, 0);
    bq.assign(Out, 0);
    rq.assign(Out, {});
    for (int o = 0; o < Out; ++o) {
      float mx = 1e-12f;
      for (int i = 0; i < In; ++i) mx = std::max(mx, std::fabs(w[o * In + i]));
      w_scale[o] = mx / kWeightMax<WeightT>;
      for (int i = 0; i < In; ++i)
        wq[o * In + i] = static_cast<WeightT>(std::lround(w[o * In + i] / w_scale[o]));
      const double acc_scale = in_scale * w_scale[o];
      bq[o] = static_cast<std::int64_t>(std::llround(b[o] / acc_scale));
      rq[o] = quadfx::kern::make_requant(acc_scale / out_scale);
    }
    packed.assign(D::kPackedWeights, 0);
    D::pack_weights(wq.data(), packed.data());
  }
  typename D::Params params() const { return {packed.data(), bq.data(), rq.data()}; }
  /// Dequantised weights (what the integer kernel effectively multiplies by).
  std::vector<float> w_dequant() const {
    std::vector<float> r(wq.size());
    for (int o = 0; o < Out; ++o)
      for (int i = 0; i < In; ++i) r[o * In + i] = static_cast<float>(wq[o * In + i]) * w_scale[o];
    return r;
  }
  std::vector<float> b_dequant() const {
    std::vector<float> r(Out);
    for (int o = 0; o < Out; ++o) r[o] = static_cast<float>(static_cast<double>(bq[o]) * in_scale * w_scale[o]);
    return r;
  }
};

inline void fill_uniform(std::vector<float>& v, std::size_t n, float lo, float hi, std::mt19937& rng) {
  std::uniform_real_distribution<float> d(lo, hi);
  v.resize(n);
  for (auto& x : v) x = d(rng);
}

}  // namespace quadfx_test
