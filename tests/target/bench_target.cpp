// quadfx-bench-target: instruction counts of the kernels under QEMU -icount.
//
// Instructions per counter tick are calibrated at start-up (icount.hpp: a loop of exactly
// 200,000 instructions; 40 / 2^N on the MPS2 boards, 31.25 / 2^N on mps3-an547 under
// -icount shift=N). Each region runs kReps times between two counter reads; the cost of an
// empty region is subtracted. Prints figures; fails only on a wrong
// result (DSP vs portable mismatch), never on a figure.
#include <cstdint>

#include "harness.hpp"
#include "icount.hpp"
#include "kernel_breakdown.hpp"
#include "quadfx/hal/board.hpp"
#include "quadfx/kernels/dense.hpp"
#include "quadfx/kernels/lstm.hpp"
#include "quadfx/kernels/reference.hpp"

using namespace quadfx::kern;

#if defined(QUADFX_KERNELS_SMALL)
#define QUADFX_KERNELS_SMALL_ON 1
#else
#define QUADFX_KERNELS_SMALL_ON 0
#endif

namespace {

using qfx_breakdown::kReps;  // regions per measurement

std::uint32_t g_lcg = 12345u;
std::uint32_t next_u32() noexcept {
  g_lcg = g_lcg * 1664525u + 1013904223u;
  return g_lcg;
}

// Instructions per call of f: the breakdown's measurement (kernel_breakdown.hpp).
using qfx_breakdown::instructions_per_call;

template <typename WeightT, int In, int Out>
struct DenseBench {
  using D = Dense<In, Out, WeightT>;
  alignas(8) WeightT row_major[In * Out];
  alignas(8) WeightT packed[D::kPackedWeights];
  std::int64_t bias[Out];
  Requant rq[Out];
  alignas(8) q15_t x[In];
  alignas(8) q15_t y[Out];
  alignas(8) q15_t y_ref[Out];

  void init() noexcept {
    for (int i = 0; i < In * Out; ++i) row_major[i] = static_cast<WeightT>(next_u32() >> (sizeof(WeightT) == 1 ? 24 : 16));
    D::pack_weights(row_major, packed);
    for (int o = 0; o < Out; ++o) {
      bias[o] = static_cast<std::int64_t>(next_u32() >> 12) - (1 << 19);
      rq[o] = make_requant(sizeof(WeightT) == 1 ? 1.0 / 4096.0 : 1.0 / (1 << 20));
    }
    for (int i = 0; i < In; ++i) x[i] = static_cast<q15_t>(next_u32() >> 16);
  }
  typename D::Params params() const noexcept { return {packed, bias, rq}; }
};

DenseBench<std::int16_t, 256, 128> g_d16;
DenseBench<std::int8_t, 256, 128> g_d8;

using Lstm16 = Lstm<45, 64, std::int16_t>;
using Lstm8 = Lstm<45, 64, std::int8_t>;
template <typename WeightT, int In = 45>
struct LstmBench {
  using L = Lstm<In, 64, WeightT>;
  alignas(8) WeightT wih[L::InputDense::kPackedWeights];
  alignas(8) WeightT whh[L::RecurrentDense::kPackedWeights];
  std::int64_t bias[256];
  Requant rq_ih[256], rq_hh[256];
  alignas(8) q15_t x[In];
  typename L::State state;
  void init() noexcept {
    for (auto& w : wih) w = static_cast<WeightT>(static_cast<std::int32_t>(next_u32() >> 24) - 128);
    for (auto& w : whh) w = static_cast<WeightT>(static_cast<std::int32_t>(next_u32() >> 24) - 128);
    for (int k = 0; k < 256; ++k) {
      bias[k] = static_cast<std::int64_t>(next_u32() >> 16) - 32768;
      rq_ih[k] = make_requant(1.0 / 2048.0);
      rq_hh[k] = make_requant(1.0 / 4096.0);
    }
    for (auto& v : x) v = static_cast<q15_t>(next_u32() >> 16);
    state.reset();
  }
  typename L::Params params() const noexcept {
    return {{wih, bias, rq_ih}, {whh, nullptr, rq_hh}};
  }
};
LstmBench<std::int16_t> g_l16;
LstmBench<std::int8_t> g_l8;
// Second layer of a stacked LSTM 45 -> 64 -> 64 (nn.LSTM(num_layers=2)): its input is layer 0's h.
LstmBench<std::int16_t, 64> g_l16b;
LstmBench<std::int8_t, 64> g_l8b;

float g_lf_wih[256 * 45], g_lf_whh[256 * 64], g_lf_b[256], g_lf_x[45];
LstmF<45, 64>::State g_lf_state;
float g_wf[256 * 128];
float g_bf[128];
float g_xf[256];
float g_yf[128];

// Baselines for the method: a plain C int16 x int16 loop at -O3 (about 5 instructions per MAC:
// two loads, a multiply-accumulate, increment, compare, branch) and a plain float32 loop on
// the single-precision FPU.
__attribute__((noinline)) void plain_c_dense_q15(const std::int16_t* w, const q15_t* x, q15_t* y) noexcept {
  for (int o = 0; o < 128; ++o) {
    std::int32_t acc = 0;
    for (int i = 0; i < 256; ++i) acc += static_cast<std::int32_t>(w[o * 256 + i]) * x[i];
    y[o] = sat16(acc >> 15);
  }
}
__attribute__((noinline)) void plain_c_dense_f32(const float* w, const float* x, float* y) noexcept {
  for (int o = 0; o < 128; ++o) {
    float acc = 0.0f;
    for (int i = 0; i < 256; ++i) acc += w[o * 256 + i] * x[i];
    y[o] = acc;
  }
}

}  // namespace

template <typename B>
double bench_dense(B& b, const char* name) {
  using D = typename B::D;
  const auto p = b.params();
  const double dsp_instr = instructions_per_call([&] { D::forward(p, b.x, b.y); });
  const double port_instr = instructions_per_call([&] { D::forward_portable(p, b.x, b.y_ref); });
  bool same = true;
  for (int o = 0; o < D::kOut; ++o) same = same && b.y[o] == b.y_ref[o];
  quadfx::hal::log_printf("BENCH dense %dx%d %s: forward %.0f instr = %.3f instr/MAC (portable %.0f = %.3f instr/MAC)%s\n",
                          D::kIn, D::kOut, name, dsp_instr, dsp_instr / D::kMacs, port_instr,
                          port_instr / D::kMacs, same ? "" : "  MISMATCH");
  QFX_CHECK(same);
  return dsp_instr / D::kMacs;
}

template <typename B>
void bench_lstm(B& b, const char* name) {
  using L = typename B::L;
  const auto p = b.params();
  const double instr = instructions_per_call([&] { L::step(p, b.x, b.state); });
  quadfx::hal::log_printf("BENCH lstm 45->64 %s: step %.0f instr = %.3f instr/MAC (%d MACs)\n", name,
                          instr, instr / L::kMacs, static_cast<int>(L::kMacs));
}

template <typename B0, typename B1>
void bench_stacked_lstm(B0& b0, B1& b1, const char* name) {
  using L0 = typename B0::L;
  using L1 = typename B1::L;
  const auto p0 = b0.params();
  const auto p1 = b1.params();
  const double instr = instructions_per_call([&] {
    L0::step(p0, b0.x, b0.state);
    L1::step(p1, b0.state.h, b1.state);
  });
  const double macs = static_cast<double>(L0::kMacs + L1::kMacs);
  quadfx::hal::log_printf("BENCH stacked lstm 45->64->64 %s: step %.0f instr = %.3f instr/MAC (%d MACs)\n", name, instr,
                          instr / macs, static_cast<int>(macs));
}

QFX_TEST(bench) {
  const qfx_icount::Calibration cal = qfx_icount::calibrate();
  qfx_breakdown::calibration() = cal;
  quadfx::hal::log_printf("kernels path: %s, icount: %u ticks for 200000 instructions = %.4f instructions per tick "
                          "(%s: %.2f MHz, shift %d), %d reps per figure\n",
                          QUADFX_KERNELS_MVE ? "MVE (VMLALDAV)" : (QUADFX_KERNELS_DSP ? (QUADFX_KERNELS_SMALL_ON ? "DSP (SMLALD/SMLAD), size-optimised" : "DSP (SMLALD/SMLAD)") : "portable"), static_cast<unsigned>(cal.ticks),
                          cal.instr_per_tick, cal.detected ? "counter clock detected" : "NOT DETECTED",
                          qfx_icount::clock_mhz(cal), cal.shift, kReps);
  QFX_CHECK(cal.detected);
  g_d16.init();
  g_d8.init();
  const double d16_per_mac = bench_dense(g_d16, "int16 weights");
  const double d8_per_mac = bench_dense(g_d8, "int8 weights");
#if QUADFX_KERNELS_MVE
  // Helium budgets per MAC (measured 0.353 on this full-range data, 0.304 at trained scale in
  // target.profile_stages, whose rows take the vector requantisation; int8 0.341).
  QFX_CHECK(d16_per_mac <= 0.40);
  QFX_CHECK(d8_per_mac <= 0.40);
#else
  (void)d16_per_mac;
  (void)d8_per_mac;
#endif
  g_l16.init();
  g_l8.init();
  bench_lstm(g_l16, "int16 weights");
  bench_lstm(g_l8, "int8 weights");
  g_l16b.init();
  g_l8b.init();
  bench_stacked_lstm(g_l16, g_l16b, "int16 weights");
  bench_stacked_lstm(g_l8, g_l8b, "int8 weights");
  for (auto& w : g_lf_wih) w = static_cast<float>(static_cast<std::int32_t>(next_u32() >> 16) - 32768) * 4e-6f;
  for (auto& w : g_lf_whh) w = static_cast<float>(static_cast<std::int32_t>(next_u32() >> 16) - 32768) * 4e-6f;
  for (auto& v : g_lf_x) v = static_cast<float>(static_cast<std::int32_t>(next_u32() >> 16) - 32768) * 3e-5f;
  g_lf_state.reset();
  const LstmF<45, 64>::Params plf{g_lf_wih, g_lf_whh, g_lf_b, nullptr};
  const double lf_instr = instructions_per_call([&] { LstmF<45, 64>::step(plf, g_lf_x, g_lf_state); });
  quadfx::hal::log_printf("BENCH lstm 45->64 float reference LstmF (double sums, libm): step %.0f instr = %.3f instr/MAC\n",
                          lf_instr, lf_instr / 27904.0);
  for (auto& w : g_wf) w = static_cast<float>(static_cast<std::int32_t>(next_u32() >> 16) - 32768) * 1e-5f;
  for (auto& v : g_xf) v = static_cast<float>(static_cast<std::int32_t>(next_u32() >> 16) - 32768) * 1e-4f;
  const DenseF<256, 128>::Params pf{g_wf, g_bf};
  const double f_instr = instructions_per_call([&] { DenseF<256, 128>::forward(pf, g_xf, g_yf); });
  quadfx::hal::log_printf("BENCH dense 256x128 float reference DenseF (double sums): %.0f instr = %.3f instr/MAC\n",
                          f_instr, f_instr / (256.0 * 128.0));
  const double c_instr = instructions_per_call([&] { plain_c_dense_q15(g_d16.row_major, g_d16.x, g_d16.y); });
  quadfx::hal::log_printf("BENCH dense 256x128 plain C int16 loop (baseline): %.0f instr = %.3f instr/MAC\n",
                          c_instr, c_instr / (256.0 * 128.0));
  const double f32_instr = instructions_per_call([&] { plain_c_dense_f32(g_wf, g_xf, g_yf); });
  quadfx::hal::log_printf("BENCH dense 256x128 plain C float32 loop (baseline): %.0f instr = %.3f instr/MAC\n",
                          f32_instr, f32_instr / (256.0 * 128.0));
}

// The shipped networks' layer shapes (policy 58-256-128-64-12 ELU, estimator LSTM 64 -> 64 and
// its 64 -> 1 head, int16 weights), stage by stage (kernel_breakdown.hpp), and the same with
// int8 weights.
QFX_TEST(breakdown) {
  using namespace qfx_breakdown;
  quadfx::hal::log_printf("breakdown of the shipped shapes (instructions):\n");
  dense_breakdown<Dense<58, 256, std::int16_t>, Act::Elu, 11>("dense int16");
  dense_breakdown<Dense<256, 128, std::int16_t>, Act::Elu, 10>("dense int16");
  dense_breakdown<Dense<128, 64, std::int16_t>, Act::Elu, 11>("dense int16");
  dense_breakdown<Dense<64, 12, std::int16_t>, Act::None, 12>("dense int16");
  dense_breakdown<Dense<64, 1, std::int16_t>, Act::None, 14>("dense int16");
  lstm_breakdown<Lstm<64, 64, std::int16_t>>("lstm int16");
  dense_breakdown<Dense<58, 256, std::int8_t>, Act::Elu, 11>("dense int8");
  dense_breakdown<Dense<256, 128, std::int8_t>, Act::Elu, 10>("dense int8");
  dense_breakdown<Dense<64, 12, std::int8_t>, Act::None, 12>("dense int8");
  lstm_breakdown<Lstm<64, 64, std::int8_t>>("lstm int8");
}

int main() { return qfx_test::run_all("bench"); }
