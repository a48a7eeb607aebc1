// quadfx-bench-kernels: host Google Benchmark of the kernels used directly (the generated
// models have their own benchmark): the walk-these-ways MLP 70-512-256-128-12 with ELU, a
// 256-128-64 MLP, one LSTM step 45 -> 64; int8 and int16 weights next to the float reference.
#include <benchmark/benchmark.h>

#include <memory>
#include <random>
#include <vector>

#include "quadfx/kernels/activations.hpp"
#include "quadfx/kernels/dense.hpp"
#include "quadfx/kernels/lstm.hpp"
#include "quadfx/kernels/reference.hpp"
#include "quantize_helpers.hpp"

using namespace quadfx::kern;
using quadfx_test::QuantDense;

namespace {

template <int In, int Out, typename W>
std::unique_ptr<QuantDense<In, Out, W>> make_layer(std::mt19937& rng, double in_scale, double out_scale) {
  auto l = std::make_unique<QuantDense<In, Out, W>>();
  const float k = 1.0f / std::sqrt(static_cast<float>(In));
  quadfx_test::fill_uniform(l->w, static_cast<std::size_t>(In) * Out, -k, k, rng);
  quadfx_test::fill_uniform(l->b, Out, -k, k, rng);
  l->quantize(in_scale, out_scale);
  return l;
}

template <typename W>
void BM_Mlp70_512_256_128_12(benchmark::State& st) {
  std::mt19937 rng(1);
  auto l1 = make_layer<70, 512, W>(rng, 1.0 / 4096, 1.0 / 2048);
  auto l2 = make_layer<512, 256, W>(rng, 1.0 / 2048, 1.0 / 2048);
  auto l3 = make_layer<256, 128, W>(rng, 1.0 / 2048, 1.0 / 2048);
  auto l4 = make_layer<128, 12, W>(rng, 1.0 / 2048, 1.0 / 2048);
  alignas(8) q15_t x[70], h1[512], h2[256], h3[128], y[12];
  for (auto& v : x) v = static_cast<q15_t>(rng() % 8192) - 4096;
  for (auto _ : st) {
    Dense<70, 512, W>::forward(l1->params(), x, h1);
    activate<Act::Elu, 11>(h1, 512);
    Dense<512, 256, W>::forward(l2->params(), h1, h2);
    activate<Act::Elu, 11>(h2, 256);
    Dense<256, 128, W>::forward(l3->params(), h2, h3);
    activate<Act::Elu, 11>(h3, 128);
    Dense<128, 12, W>::forward(l4->params(), h3, y);
    benchmark::DoNotOptimize(y);
  }
  st.counters["MACs"] = 70 * 512 + 512 * 256 + 256 * 128 + 128 * 12;
}

void BM_Mlp70_512_256_128_12_Float(benchmark::State& st) {
  std::mt19937 rng(1);
  auto l1 = make_layer<70, 512, std::int16_t>(rng, 1, 1);
  auto l2 = make_layer<512, 256, std::int16_t>(rng, 1, 1);
  auto l3 = make_layer<256, 128, std::int16_t>(rng, 1, 1);
  auto l4 = make_layer<128, 12, std::int16_t>(rng, 1, 1);
  float x[70], h1[512], h2[256], h3[128], y[12];
  for (auto& v : x) v = static_cast<float>(rng() % 1000) / 500.0f - 1.0f;
  for (auto _ : st) {
    DenseF<70, 512>::forward({l1->w.data(), l1->b.data()}, x, h1);
    activate_f<Act::Elu>(h1, 512);
    DenseF<512, 256>::forward({l2->w.data(), l2->b.data()}, h1, h2);
    activate_f<Act::Elu>(h2, 256);
    DenseF<256, 128>::forward({l3->w.data(), l3->b.data()}, h2, h3);
    activate_f<Act::Elu>(h3, 128);
    DenseF<128, 12>::forward({l4->w.data(), l4->b.data()}, h3, y);
    benchmark::DoNotOptimize(y);
  }
}

template <typename W>
void BM_Mlp256_128_64(benchmark::State& st) {
  std::mt19937 rng(2);
  auto l1 = make_layer<256, 128, W>(rng, 1.0 / 4096, 1.0 / 2048);
  auto l2 = make_layer<128, 64, W>(rng, 1.0 / 2048, 1.0 / 2048);
  alignas(8) q15_t x[256], h[128], y[64];
  for (auto& v : x) v = static_cast<q15_t>(rng() % 8192) - 4096;
  for (auto _ : st) {
    Dense<256, 128, W>::forward(l1->params(), x, h);
    activate<Act::Elu, 11>(h, 128);
    Dense<128, 64, W>::forward(l2->params(), h, y);
    benchmark::DoNotOptimize(y);
  }
}

void BM_Mlp256_128_64_Float(benchmark::State& st) {
  std::mt19937 rng(2);
  auto l1 = make_layer<256, 128, std::int16_t>(rng, 1, 1);
  auto l2 = make_layer<128, 64, std::int16_t>(rng, 1, 1);
  float x[256], h[128], y[64];
  for (auto& v : x) v = static_cast<float>(rng() % 1000) / 500.0f - 1.0f;
  for (auto _ : st) {
    DenseF<256, 128>::forward({l1->w.data(), l1->b.data()}, x, h);
    activate_f<Act::Elu>(h, 128);
    DenseF<128, 64>::forward({l2->w.data(), l2->b.data()}, h, y);
    benchmark::DoNotOptimize(y);
  }
}

template <typename W>
void BM_LstmStep45_64(benchmark::State& st) {
  std::mt19937 rng(3);
  auto ih = make_layer<45, 256, W>(rng, 1.0 / 4096, 1.0 / 4096);
  auto hh = make_layer<64, 256, W>(rng, 1.0 / 32768, 1.0 / 4096);
  using L = Lstm<45, 64, W>;
  const typename L::Params p{{ih->packed.data(), ih->bq.data(), ih->rq.data()}, {hh->packed.data(), nullptr, hh->rq.data()}};
  typename L::State s;
  s.reset();
  alignas(8) q15_t x[45];
  for (auto& v : x) v = static_cast<q15_t>(rng() % 8192) - 4096;
  for (auto _ : st) {
    L::step(p, x, s);
    benchmark::DoNotOptimize(s);
  }
}

void BM_LstmStep45_64_Float(benchmark::State& st) {
  std::mt19937 rng(3);
  std::vector<float> wih, whh, bih, bhh;
  quadfx_test::fill_uniform(wih, 256 * 45, -0.125f, 0.125f, rng);
  quadfx_test::fill_uniform(whh, 256 * 64, -0.125f, 0.125f, rng);
  quadfx_test::fill_uniform(bih, 256, -0.125f, 0.125f, rng);
  quadfx_test::fill_uniform(bhh, 256, -0.125f, 0.125f, rng);
  LstmF<45, 64>::State s;
  s.reset();
  float x[45];
  for (auto& v : x) v = static_cast<float>(rng() % 1000) / 500.0f - 1.0f;
  const LstmF<45, 64>::Params p{wih.data(), whh.data(), bih.data(), bhh.data()};
  for (auto _ : st) {
    LstmF<45, 64>::step(p, x, s);
    benchmark::DoNotOptimize(s);
  }
}

}  // namespace

BENCHMARK(BM_Mlp70_512_256_128_12<std::int16_t>);
BENCHMARK(BM_Mlp70_512_256_128_12<std::int8_t>);
BENCHMARK(BM_Mlp70_512_256_128_12_Float);
BENCHMARK(BM_Mlp256_128_64<std::int16_t>);
BENCHMARK(BM_Mlp256_128_64<std::int8_t>);
BENCHMARK(BM_Mlp256_128_64_Float);
BENCHMARK(BM_LstmStep45_64<std::int16_t>);
BENCHMARK(BM_LstmStep45_64<std::int8_t>);
BENCHMARK(BM_LstmStep45_64_Float);
BENCHMARK_MAIN();
