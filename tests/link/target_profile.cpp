// quadfx-profile: per-stage instruction counts of one control tick on the board (QEMU -icount),
// the profiling build. Prints figures; checks that the stages add up and that the tick, the two
// networks and the stack stay within their budgets (below).
//
// Stages of a policy tick, in the order the firmware runs them (AdaptiveController's policy
// step, split with the public PolicyCore / generated model calls it is made of):
//   link_rx      decode the Sensor + Sync frames of the period (FrameDecoder, decode_body)
//   safety       sensor checks, command clamps, actuation clamps (Supervisor)
//   est_input    estimator input build (PolicyCore::estimator_input)
//   estimator    LSTM estimator (generated model, forward_float: quantise, LSTM, dequantise)
//   decision     friction clamp + decision table + rate limit
//   observation  gait clock, reference gait, contact schedule, observation (PolicyCore::prepare)
//   policy       policy MLP (generated model, forward_float)
//   pd           action -> joint targets and gains (PolicyCore::apply)
//   link_tx      encode the Actuation + Telemetry frames
// and, as a cross-check, the whole AdaptiveController::step on the same inputs.
//
// The frames encoded in link_tx carry what a running board sends, not zeros: a real
// ControlLoop, set up as quadfx-fw sets it up (board counter, network trace), runs the same
// controller on the same sensor frames (four periods per policy tick, its own Sensor + Sync
// stream), and the profile's Actuation frame takes that loop's header and status counters of
// its policy period, the Telemetry frame its stage counts and network trace (COBS and CRC
// costs depend on the bytes). That loop's controller is also the cross-check: its policy
// period's controller stage count is AdaptiveController::step alone.
// Counter: SysTick at the board's clock; instructions per tick are calibrated at start-up
// (icount.hpp: 40 / 2^N on the MPS2 boards, 31.25 / 2^N on mps3-an547 under -icount shift=N).
//
// A third test breaks the two networks down per layer and per stage (kernel_breakdown.hpp),
// on the shipped networks' own layer types with seeded data of trained-network scale.
#include <cmath>
#include <cstdint>

#include "harness.hpp"
#include "icount.hpp"
#include "kernel_breakdown.hpp"
#include "quadfx/app/board_controller.hpp"
#include "quadfx/app/control_loop.hpp"
#include "quadfx/app/safety.hpp"
#include "quadfx/hal/board.hpp"
#include "quadfx/link/protocol.hpp"

namespace ql = quadfx::link;
namespace fw = quadfx::fw;
namespace app = quadfx::app;
namespace hal = quadfx::hal;

namespace {

template <class C>
struct AdaptiveTraits;
template <class P, class E, class T>
struct AdaptiveTraits<fw::AdaptiveController<P, E, T>> {
  using Policy = P;
  using Estimator = E;
  using Table = T;
};
using Traits = AdaptiveTraits<app::AdaptiveBoardController>;

// Instruction budgets of a policy tick (QEMU -icount) and of the stack the profile uses.
#if QUADFX_KERNELS_MVE
// Cortex-M55 (Helium): measured tick 49,510, estimator 14,339, policy 20,463.
constexpr double kBudgetTick = 50000.0;
constexpr double kBudgetEstimator = 15000.0;
constexpr double kBudgetPolicy = 21500.0;
#else
constexpr double kBudgetTick = 110000.0;
constexpr double kBudgetEstimator = 40000.0;
constexpr double kBudgetPolicy = 54000.0;
#endif
constexpr std::uint32_t kBudgetStackBytes = 6800u;

enum Stage { kRx, kSafety, kEstInput, kEstimator, kDecision, kObservation, kPolicy, kPd, kTx, kNum };
const char* const kNames[kNum] = {"link_rx", "safety", "est_input", "estimator", "decision",
                                  "observation", "policy", "pd", "link_tx"};

constexpr int kTicks = 200;  // policy ticks measured
double kInstrPerTick = 0.0;  // set by calibrate() before anything is measured

void calibrate() {
  const qfx_icount::Calibration c = qfx_icount::calibrate();
  qfx_breakdown::calibration() = c;
  kInstrPerTick = c.instr_per_tick;
  hal::log_printf("icount calibration: %u ticks for 200000 instructions: %.4f instructions per tick (%s: %.2f MHz)\n",
                  static_cast<unsigned>(c.ticks), c.instr_per_tick,
                  c.detected ? "counter clock detected" : "NOT DETECTED", qfx_icount::clock_mhz(c));
  QFX_CHECK(c.detected);
}

struct Acc {
  double sum[kNum] = {};
  std::uint32_t max[kNum] = {};
  double whole_sum = 0;
  std::uint32_t whole_max = 0;
  double loop_sum = 0;  // the board loop's own policy period, ControlLoop::run_period start to end
  std::uint32_t loop_max = 0;
};

fw::Sensors sensors_at(int k) {
  fw::Sensors s;
  const float t = 0.02f * static_cast<float>(k);
  s.projected_gravity = {0.02f * std::sin(t), 0.02f * std::cos(t), -0.9996f};
  s.omega_body_rad_s = {0.1f * std::sin(3.0f * t), 0.1f * std::cos(2.0f * t), 0.05f};
  for (int j = 0; j < fw::kNumJoints; ++j) {
    const auto u = static_cast<unsigned>(j);
    s.q_rad[u] = fw::kGo1.default_q_rad[u] + 0.2f * std::sin(6.0f * t + 0.5f * static_cast<float>(j));
    s.qd_rad_s[u] = 1.2f * std::cos(6.0f * t + 0.5f * static_cast<float>(j));
  }
  return s;
}

app::AdaptiveBoardController g_whole;
// Frames out to a sink; the board counter (24 bits on the QEMU boards) as quadfx-fw counts.
app::ControlLoop g_loop(g_whole, fw::kGo1, [](void*, const std::uint8_t*, std::size_t) {}, nullptr);
fw::PolicyCore g_core(fw::kGo1);
typename Traits::Estimator::State g_est_state{};
app::Supervisor g_sup(fw::kGo1);
Acc g_acc;

inline std::uint32_t since(std::uint32_t t0) { return hal::counter_elapsed(t0, hal::counter_now()); }

void run_profile() {
  fw::Commands cmd;
  cmd.vx_mps = 1.0f;
  float est_in[fw::kEstimatorInputSize];
  float obs[fw::kPolicyObsSize];
  float action[fw::kActionSize];
  float h_com = 0.0f;
  std::uint8_t wire[2 * ql::kMaxWireSize];
  ql::FrameDecoder dec;
  g_core.reset();
  g_est_state.reset();
  g_loop.set_counter(&hal::counter_now, 0x00FFFFFFu);
  g_loop.set_network_trace(&app::network_trace<app::AdaptiveBoardController>, &g_whole);
  g_loop.reset();  // also resets g_whole
  std::uint16_t seq = 0, loop_seq = 0;
  std::uint32_t loop_tick = 0;
  for (int k = 0; k < kTicks; ++k) {
    std::uint32_t c[kNum] = {};
    const fw::Sensors s_in = sensors_at(k);
    // Host side (not measured): the period's frames.
    ql::SensorFrame sf;
    sf.tick = static_cast<std::uint32_t>(k + 1);
    sf.sensors = s_in;
    sf.commands = cmd;
    std::size_t n = ql::encode(sf, seq++, wire, sizeof wire);
    n += ql::encode(ql::SyncFrame{sf.tick, 0}, seq++, wire + n, sizeof wire - n);

    std::uint32_t t0 = hal::counter_now();
    ql::SensorFrame rx;
    for (std::size_t i = 0; i < n;) {
      ql::FrameDecoder::Result r;
      i += dec.feed(wire + i, n - i, r);
      if (r == ql::FrameDecoder::Result::Frame && dec.frame().type == ql::FrameType::Sensor)
        ql::decode_body(dec.frame().body, dec.frame().body_size, rx);
    }
    c[kRx] = since(t0);

    t0 = hal::counter_now();
    const bool ok = g_sup.check_sensors(rx.sensors) == app::SensorCheck::Ok;
    fw::Commands cc = rx.commands;
    g_sup.clamp_commands(cc, rx.gait_raw);
    c[kSafety] = since(t0);
    QFX_CHECK(ok);

    t0 = hal::counter_now();
    g_core.estimator_input(rx.sensors, cc, est_in);
    c[kEstInput] = since(t0);

    t0 = hal::counter_now();
    float mu_raw[1];
    Traits::Estimator::forward_float(est_in, g_est_state, mu_raw);
    c[kEstimator] = since(t0);

    t0 = hal::counter_now();
    float mu = std::isfinite(mu_raw[0]) ? mu_raw[0] : 0.0f;
    mu = mu < 0.0f ? 0.0f : (mu > 2.0f ? 2.0f : mu);
    const float target = Traits::Table::lookup(mu, std::sqrt(cc.vx_mps * cc.vx_mps + cc.vy_mps * cc.vy_mps));
    const float dmax = 0.2f * fw::Rates::kPolicyDt;
    float dh = target - h_com;
    dh = dh < -dmax ? -dmax : (dh > dmax ? dmax : dh);
    h_com += dh;
    fw::Commands c2 = cc;
    c2.com_height_offset_m = h_com;
    c[kDecision] = since(t0);

    t0 = hal::counter_now();
    g_core.prepare(rx.sensors, c2, obs);
    c[kObservation] = since(t0);

    t0 = hal::counter_now();
    Traits::Policy::forward_float(obs, action);
    c[kPolicy] = since(t0);

    // The real loop on the same sensors, one policy tick = kDecimation periods (not measured
    // here; its controller period is the cross-check). Keep its policy period's frames.
    ql::ActuationFrame loop_af;
    ql::TelemetryFrame loop_tf;
    std::uint32_t whole = 0, loop_total = 0;
    for (int p = 0; p < fw::Rates::kDecimation; ++p) {
      ql::SensorFrame lf = sf;
      lf.tick = ++loop_tick;
      std::uint8_t lw[2 * ql::kMaxWireSize];
      std::size_t ln = ql::encode(lf, loop_seq++, lw, sizeof lw);
      ln += ql::encode(ql::SyncFrame{lf.tick, 0}, loop_seq++, lw + ln, sizeof lw - ln);
      g_loop.receive(lw, ln);
      if (g_loop.last_output().flags & ql::kActuationFlagPolicyTick) {
        loop_af = g_loop.last_output();
        loop_tf = g_loop.last_telemetry();
        whole = loop_tf.stages[static_cast<std::size_t>(ql::Stage::Controller)];
        loop_total = loop_tf.stages[static_cast<std::size_t>(ql::Stage::Total)];
      }
    }
    QFX_CHECK(whole > 0);

    ql::ActuationFrame af = loop_af;
    t0 = hal::counter_now();
    g_core.apply(action, af.actuation);
    c[kPd] = since(t0);

    t0 = hal::counter_now();
    g_sup.clamp_actuation(rx.sensors, af.actuation);
    c[kSafety] += since(t0);

    t0 = hal::counter_now();
    ql::TelemetryFrame tf = loop_tf;
    tf.telemetry = g_core.telemetry();
    std::size_t m = ql::encode(af, seq, wire, sizeof wire);
    m += ql::encode(tf, seq, wire + m, sizeof wire - m);
    c[kTx] = since(t0);
    QFX_CHECK(m > 0);

    // The control periods up to the next policy tick, as the board's loop runs them (not
    // measured): the reference gait advances there, and the position hold's odometry weighs
    // the feet's loads there rather than in the policy tick.
    for (int p = 1; p < fw::Rates::kDecimation; ++p) g_core.control_step(rx.sensors, c2, af.actuation);

    for (int i = 0; i < kNum; ++i) {
      g_acc.sum[i] += c[i];
      if (c[i] > g_acc.max[i]) g_acc.max[i] = c[i];
    }
    g_acc.whole_sum += whole;
    if (whole > g_acc.whole_max) g_acc.whole_max = whole;
    g_acc.loop_sum += loop_total;
    if (loop_total > g_acc.loop_max) g_acc.loop_max = loop_total;
  }
}

}  // namespace

// The boot self-test of quadfx-fw passes on the board, and it catches a wrong golden step.
QFX_TEST(boot_self_test_matches_the_golden_vectors) {
  const app::SelfTestResult r = app::board_self_test();
  QFX_CHECK(r.policy_steps > 0 && r.estimator_steps > 0);
  QFX_CHECK_EQ(r.failures(), 0);
  namespace pg = ::quadfx::weights::policy::golden;
  static std::int16_t wrong[pg::kSteps][Traits::Policy::kOutputSize];
  for (int s = 0; s < pg::kSteps; ++s)
    for (int i = 0; i < Traits::Policy::kOutputSize; ++i) wrong[s][i] = pg::kOutputQ[s][i];
  wrong[3][5] = static_cast<std::int16_t>(wrong[3][5] ^ 1);
  QFX_CHECK_EQ((app::golden_mismatches<Traits::Policy>(pg::kRawInput, pg::kInputQ, wrong)), 1);
}

QFX_TEST(per_stage_instruction_counts_policy_tick) {
  calibrate();
  hal::stack_paint();
  run_profile();
  double total = 0.0, nets = 0.0;
  hal::log_printf("quadfx-profile on %s (%s), -icount shift %d: instructions per policy tick, mean / max over %d ticks\n",
                  hal::board_name(), app::kAdaptiveControllerName, qfx_breakdown::calibration().shift, kTicks);
  for (int i = 0; i < kNum; ++i) {
    const double mean = g_acc.sum[i] / kTicks * kInstrPerTick;
    total += mean;
    if (i == kEstimator || i == kPolicy) nets += mean;
    hal::log_printf("  %-12s %9.0f / %9.0f\n", kNames[i], mean, g_acc.max[i] * kInstrPerTick);
  }
  const double whole = g_acc.whole_sum / kTicks * kInstrPerTick;
  hal::log_printf("  %-12s %9.0f\n", "tick total", total);
  hal::log_printf("  %-12s %9.0f (AdaptiveController::step alone, policy tick; max %.0f)\n", "controller", whole,
                  g_acc.whole_max * kInstrPerTick);
  const double loop = g_acc.loop_sum / kTicks * kInstrPerTick;
  hal::log_printf("  %-12s %9.0f (ControlLoop::run_period of the policy period, the board's path; max %.0f)\n",
                  "loop period", loop, g_acc.loop_max * kInstrPerTick);
  hal::log_printf("  network kernels (estimator + policy) %.0f = %.1f%% of the tick; everything else %.0f = %.1f%%\n",
                  nets, 100.0 * nets / total, total - nets, 100.0 * (total - nets) / total);
  hal::log_printf("  policy models: %u + %u MACs, %u + %u weight bytes\n",
                  static_cast<unsigned>(Traits::Policy::kMacs), static_cast<unsigned>(Traits::Estimator::kMacs),
                  static_cast<unsigned>(Traits::Policy::kWeightBytes),
                  static_cast<unsigned>(Traits::Estimator::kWeightBytes));
  // The split pieces are the controller's own calls: their sum must be close to the whole.
  const double split = total - (g_acc.sum[kRx] + g_acc.sum[kSafety] + g_acc.sum[kTx]) / kTicks * kInstrPerTick;
  QFX_CHECK(split > 0.8 * whole && split < 1.2 * whole);
  // Budgets: about 10 % above the figures measured on the boards (firmware/app/README.md);
  // -icount makes the counts deterministic, so a change that costs more fails here.
  const double est = g_acc.sum[kEstimator] / kTicks * kInstrPerTick;
  const double pol = g_acc.sum[kPolicy] / kTicks * kInstrPerTick;
  const std::uint32_t stack = hal::stack_high_water_bytes();
  hal::log_printf("  budgets: tick %.0f (loop period %.0f) of %.0f, estimator %.0f of %.0f, policy %.0f of %.0f, "
                  "stack %u of %u bytes high-water\n",
                  total, loop, kBudgetTick, est, kBudgetEstimator, pol, kBudgetPolicy, static_cast<unsigned>(stack),
                  static_cast<unsigned>(kBudgetStackBytes));
  QFX_CHECK(total <= kBudgetTick);
  QFX_CHECK(loop > 0.5 * total && loop <= kBudgetTick);  // the board's own loop, not only the split
  QFX_CHECK(est <= kBudgetEstimator);
  QFX_CHECK(pol <= kBudgetPolicy);
  QFX_CHECK(stack <= kBudgetStackBytes);
  QFX_CHECK(stack > 256);  // the paint reached the profile's frames
}

#if QUADFX_PROFILE_BREAKDOWN
// The shipped networks layer by layer (types from the generated headers; the activation
// formats are those of policy.cpp's Model::forward).
QFX_TEST(per_layer_breakdown_of_the_networks) {
  namespace pol = ::quadfx::weights::policy;
  namespace est = ::quadfx::weights::estimator;
  namespace kern = ::quadfx::kern;
  if (qfx_breakdown::calibration().instr_per_tick == 0.0) calibrate();
  hal::log_printf("per-layer breakdown (instructions; seeded data at trained-network scale, kernel_breakdown.hpp):\n");
  double total = 0.0;
  auto add = [&](const qfx_breakdown::DenseFigures& f) { total += f.fused; };  // as Model::forward calls them
  add(qfx_breakdown::dense_breakdown<pol::Layer0, kern::Act::Elu, 11>("policy layer 0"));
  const qfx_breakdown::DenseFigures l1 = qfx_breakdown::dense_breakdown<pol::Layer1, kern::Act::Elu, 10>("policy layer 1");
  add(l1);
#if QUADFX_KERNELS_MVE
  QFX_CHECK(l1.forward <= 0.35 * pol::Layer1::kMacs);  // Helium int16 256x128 (measured 0.304 per MAC)
#endif
  add(qfx_breakdown::dense_breakdown<pol::Layer2, kern::Act::Elu, 11>("policy layer 2"));
  add(qfx_breakdown::dense_breakdown<pol::Layer3, kern::Act::None, 12>("policy layer 3"));
  hal::log_printf("  policy layers with their activations (forward_act) %.0f (the policy stage adds quantise/dequantise and calls)\n", total);
  const double lstm = qfx_breakdown::lstm_breakdown<est::Lstm>("estimator lstm");
  const qfx_breakdown::DenseFigures head = qfx_breakdown::dense_breakdown<est::Layer0, kern::Act::None, 14>("estimator head");
  hal::log_printf("  estimator lstm + head %.0f\n", lstm + head.forward);
  QFX_CHECK(total > 0.0 && lstm > 0.0);
}
#endif

int main() { return qfx_test::run_all("profile"); }
