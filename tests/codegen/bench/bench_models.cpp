// Host benchmark of generated models: integer forward (int8 / int16 weights), the float
// wrapper, and the float reference ops (kern::DenseF / LstmF) on the same float weights.
//   quadfx-bench-models [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "quadfx/weights/bench_lstm_i16.hpp"
#include "quadfx/weights/bench_lstm_i8.hpp"
#include "quadfx/weights/bench_small_i16.hpp"
#include "quadfx/weights/bench_small_i8.hpp"
#include "quadfx/weights/bench_wtw_i16.hpp"
#include "quadfx/weights/bench_wtw_i8.hpp"
#include "quadfx/codegen/example.hpp"
#include "quadfx/codegen/float_model.hpp"
#include "quadfx/codegen/safetensors.hpp"
#include "quadfx/kernels/reference.hpp"

namespace qc = quadfx::codegen;
namespace kern = quadfx::kern;

namespace {

std::vector<float> random_input(int n, std::uint64_t seed) {
  qc::SeededRng rng(seed);
  std::vector<float> v(static_cast<std::size_t>(n));
  for (auto& x : v) x = static_cast<float>(rng.normal());
  return v;
}

template <typename M>
void BM_Int(benchmark::State& st) {
  const auto raw = random_input(M::kInputSize, 1);
  alignas(8) kern::q15_t x[M::kInputSize];
  kern::q15_t y[M::kOutputSize];
  M::quantize_input(raw.data(), x);
  for (auto _ : st) {
    M::forward(x, y);
    benchmark::DoNotOptimize(y);
    benchmark::ClobberMemory();
  }
  st.counters["MACs"] = static_cast<double>(M::kMacs);
  st.counters["ns/MAC"] = benchmark::Counter(static_cast<double>(M::kMacs) * static_cast<double>(st.iterations()),
                                             benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

template <typename M>
void BM_IntLstm(benchmark::State& st) {
  const auto raw = random_input(M::kInputSize, 2);
  alignas(8) kern::q15_t x[M::kInputSize];
  kern::q15_t y[M::kOutputSize];
  M::quantize_input(raw.data(), x);
  typename M::State s;
  s.reset();
  for (auto _ : st) {
    M::forward(x, s, y);
    benchmark::DoNotOptimize(y);
    benchmark::ClobberMemory();
  }
  st.counters["MACs"] = static_cast<double>(M::kMacs);
}

template <typename M>
void BM_FloatWrapper(benchmark::State& st) {
  const auto raw = random_input(M::kInputSize, 3);
  float y[M::kOutputSize];
  for (auto _ : st) {
    M::forward_float(raw.data(), y);
    benchmark::DoNotOptimize(y);
    benchmark::ClobberMemory();
  }
}

// Float reference: the kernels' DenseF chain on the float weights of the same model.
struct FloatMlp {
  std::vector<std::vector<float>> w, b;
  explicit FloatMlp(const std::string& name, int layers) {
    const auto f = qc::read_safetensors(std::string(QUADFX_BENCH_MODELS) + "/" + name + ".safetensors");
    for (int l = 0; l < layers; ++l) {
      const auto& wt = f.get("actor." + std::to_string(2 * l) + ".weight").values;
      const auto& bt = f.get("actor." + std::to_string(2 * l) + ".bias").values;
      w.emplace_back(wt.begin(), wt.end());
      b.emplace_back(bt.begin(), bt.end());
    }
  }
};

void BM_FloatRefWtw(benchmark::State& st) {
  const FloatMlp m("bench_wtw_i16", 4);
  const auto x = random_input(70, 4);
  float a[512], b[512], y[12];
  for (auto _ : st) {
    kern::DenseF<70, 512>::forward({m.w[0].data(), m.b[0].data()}, x.data(), a);
    kern::activate_f<kern::Act::Elu>(a, 512);
    kern::DenseF<512, 256>::forward({m.w[1].data(), m.b[1].data()}, a, b);
    kern::activate_f<kern::Act::Elu>(b, 256);
    kern::DenseF<256, 128>::forward({m.w[2].data(), m.b[2].data()}, b, a);
    kern::activate_f<kern::Act::Elu>(a, 128);
    kern::DenseF<128, 12>::forward({m.w[3].data(), m.b[3].data()}, a, y);
    benchmark::DoNotOptimize(y);
    benchmark::ClobberMemory();
  }
  st.counters["MACs"] = 201216;
}

void BM_FloatRefSmall(benchmark::State& st) {
  const FloatMlp m("bench_small_i16", 2);
  const auto x = random_input(256, 5);
  float a[128], y[64];
  for (auto _ : st) {
    kern::DenseF<256, 128>::forward({m.w[0].data(), m.b[0].data()}, x.data(), a);
    kern::activate_f<kern::Act::Elu>(a, 128);
    kern::DenseF<128, 64>::forward({m.w[1].data(), m.b[1].data()}, a, y);
    benchmark::DoNotOptimize(y);
    benchmark::ClobberMemory();
  }
  st.counters["MACs"] = 256 * 128 + 128 * 64;
}

void BM_FloatRefLstm(benchmark::State& st) {
  const auto f = qc::read_safetensors(std::string(QUADFX_BENCH_MODELS) + "/bench_lstm_i16.safetensors");
  auto vec = [&](const char* n) {
    const auto& v = f.get(n).values;
    return std::vector<float>(v.begin(), v.end());
  };
  const auto wih = vec("lstm.weight_ih_l0"), whh = vec("lstm.weight_hh_l0"), bih = vec("lstm.bias_ih_l0"), bhh = vec("lstm.bias_hh_l0");
  using L = kern::LstmF<45, 64>;
  const L::Params p{wih.data(), whh.data(), bih.data(), bhh.data()};
  L::State s;
  s.reset();
  const auto x = random_input(45, 6);
  for (auto _ : st) {
    L::step(p, x.data(), s);
    benchmark::DoNotOptimize(s.h);
    benchmark::ClobberMemory();
  }
  st.counters["MACs"] = 4 * 64 * (45 + 64);
}

// The host float model (double, runtime sizes): what the simulator's --float mode costs.
void BM_FloatModelWtw(benchmark::State& st) {
  const auto fm = qc::load_float_model(std::string(QUADFX_BENCH_MODELS) + "/bench_wtw_i16.spec.json");
  const auto x = random_input(70, 7);
  float y[12];
  for (auto _ : st) {
    fm.forward(x.data(), nullptr, y);
    benchmark::DoNotOptimize(y);
  }
}

}  // namespace

BENCHMARK(BM_Int<quadfx::weights::bench_wtw_i8::Model>)->Name("wtw_70_512_256_128_12/int8");
BENCHMARK(BM_Int<quadfx::weights::bench_wtw_i16::Model>)->Name("wtw_70_512_256_128_12/int16");
BENCHMARK(BM_FloatWrapper<quadfx::weights::bench_wtw_i8::Model>)->Name("wtw_70_512_256_128_12/int8_float_wrapper");
BENCHMARK(BM_FloatRefWtw)->Name("wtw_70_512_256_128_12/float_reference");
BENCHMARK(BM_FloatModelWtw)->Name("wtw_70_512_256_128_12/float_model_double");
BENCHMARK(BM_Int<quadfx::weights::bench_small_i8::Model>)->Name("small_256_128_64/int8");
BENCHMARK(BM_Int<quadfx::weights::bench_small_i16::Model>)->Name("small_256_128_64/int16");
BENCHMARK(BM_FloatRefSmall)->Name("small_256_128_64/float_reference");
BENCHMARK(BM_IntLstm<quadfx::weights::bench_lstm_i8::Model>)->Name("lstm_45_64_step/int8");
BENCHMARK(BM_IntLstm<quadfx::weights::bench_lstm_i16::Model>)->Name("lstm_45_64_step/int16");
BENCHMARK(BM_FloatRefLstm)->Name("lstm_45_64_step/float_reference");

BENCHMARK_MAIN();
