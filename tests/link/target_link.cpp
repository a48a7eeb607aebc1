// On-board test of the link and the control loop (QEMU, label target): the golden frames
// encode to the same bytes as on the host, decoding and every-bit-flip rejection work on the
// target, the loop's failsafe ladder (hold, stance, damping, recovery) behaves as in the host
// unit tests, and the supervisor's actuation limits hold on the same random and adversarial
// cases as the host property test (limit_cases.hpp).
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "harness.hpp"
#include "limit_cases.hpp"
#include "link_golden.hpp"
#include "quadfx/app/control_loop.hpp"
#include "quadfx/fw/contact.hpp"
#include "quadfx/fw/fastmath.hpp"
#include "quadfx/fw/gait.hpp"
#include "quadfx/fw/joint_lanes.hpp"
#include "quadfx/fw/observation.hpp"
#include "quadfx/fw/policy_core.hpp"
#include "quadfx/fw/reference_controller.hpp"
#include "quadfx/fw/state_estimator.hpp"
#include "quadfx/link/cobs.hpp"
#include "quadfx/link/crc32.hpp"
#include "quadfx/link/protocol.hpp"

namespace ql = quadfx::link;
namespace fw = quadfx::fw;
namespace app = quadfx::app;

namespace {

std::uint8_t g_tx[16384];
std::size_t g_tx_size = 0;
void tx(void*, const std::uint8_t* d, std::size_t n) {
  for (std::size_t i = 0; i < n && g_tx_size < sizeof g_tx; ++i) g_tx[g_tx_size++] = d[i];
}

/// A short stance rung, so the whole ladder fits in the transmit buffer.
app::LoopConfig short_ladder() {
  app::LoopConfig c;
  c.safety.stance_max_periods = 6;
  return c;
}

fw::ReferenceController g_controller;
app::ControlLoop g_loop(g_controller, fw::kGo1, &tx, nullptr, short_ladder());
std::uint16_t g_seq = 0;

void period(std::uint32_t tick, const fw::Sensors* s) {
  std::uint8_t w[ql::kMaxWireSize];
  if (s) {
    ql::SensorFrame f = ql::golden::sensor_frame();
    f.tick = tick;
    f.sensors = *s;
    g_loop.receive(w, ql::encode(f, g_seq++, w, sizeof w));
  }
  g_loop.receive(w, ql::encode(ql::SyncFrame{tick, 0}, g_seq++, w, sizeof w));
}

}  // namespace

QFX_TEST(crc32_check_value) {
  const std::uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  QFX_CHECK_EQ(ql::crc32(check, sizeof check), 0xCBF43926u);
}

// The board's CRC (word path, and the 16-byte MVE blocks on the M55) against the bit-by-bit
// definition on every length 0..600 at every start offset 0..3, over pseudo-random bytes with
// runs of zeros and 0xFF, and in two pieces through crc32_update.
QFX_TEST(crc32_equals_the_bitwise_definition) {
  static std::uint8_t buf[608];
  std::uint32_t x = 0x2545F491u;
  for (std::size_t i = 0; i < sizeof buf; ++i) {
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    buf[i] = (i % 97) < 9 ? 0x00u : ((i % 89) < 5 ? 0xFFu : static_cast<std::uint8_t>(x >> 11));
  }
  auto bitwise = [](const std::uint8_t* p, std::size_t n) {
    std::uint32_t c = 0xFFFFFFFFu;
    for (std::size_t i = 0; i < n; ++i) {
      c ^= p[i];
      for (int b = 0; b < 8; ++b) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
    }
    return c ^ 0xFFFFFFFFu;
  };
  int bad = 0;
  for (std::size_t offset = 0; offset < 4; ++offset) {
    std::uint32_t want = 0xFFFFFFFFu;  // the running bitwise register, one byte at a time
    const std::uint8_t* p = buf + offset;
    for (std::size_t len = 0; len <= 600; ++len) {
      bad += ql::crc32(p, len) != (want ^ 0xFFFFFFFFu);
      if (len == 600) break;
      want ^= p[len];
      for (int b = 0; b < 8; ++b) want = (want & 1u) ? (0xEDB88320u ^ (want >> 1)) : (want >> 1);
    }
  }
  for (std::size_t cut = 0; cut <= 100; ++cut) {
    std::uint32_t reg = ql::crc32_update(ql::kCrc32Init, buf + 1, cut);
    reg = ql::crc32_update(reg, buf + 1 + cut, 400 - cut);
    bad += ql::crc32_final(reg) != bitwise(buf + 1, 400);
  }
  QFX_CHECK_EQ(bad, 0);
}

// The board's COBS encoder and stream decoder (words, and 16-byte vectors on the M55) against
// the byte-by-byte definition on lengths 0..600, over bytes with zero runs of 1..40, long runs
// without a zero (the 254-byte blocks) and all-zero stretches.
QFX_TEST(cobs_encode_and_stream_decode_equal_the_bytewise_definition) {
  static std::uint8_t in[600], out[700], want[700];
  std::uint32_t x = 0x9E3779B9u;
  auto next = [&x]() {
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    return x;
  };
  int bad = 0;
  for (int pattern = 0; pattern < 4; ++pattern) {
    for (std::size_t i = 0; i < sizeof in;) {
      const std::uint32_t r = next();
      const std::size_t run = 1 + (r >> 8) % (pattern == 1 ? 300u : 40u);
      const bool zeros = pattern == 3 ? (r & 1u) : (r & 7u) == 0;
      for (std::size_t k = 0; k < run && i < sizeof in; ++k, ++i)
        in[i] = zeros ? 0 : static_cast<std::uint8_t>(1 + next() % 255);
    }
    for (std::size_t len = 0; len <= sizeof in; len += (pattern == 0 ? 1 : 7)) {
      // The definition: a code byte per block of at most 254 data bytes, a block ending at each zero.
      std::size_t w = 1, code_at = 0;
      for (std::size_t i = 0; i < len; ++i) {
        if (in[i] == 0) {
          want[code_at] = static_cast<std::uint8_t>(w - code_at);
          code_at = w++;
          continue;
        }
        want[w++] = in[i];
        if (w - code_at == 0xFF) {
          want[code_at] = 0xFF;
          code_at = w++;
        }
      }
      want[code_at] = static_cast<std::uint8_t>(w - code_at);
      const std::size_t n = ql::cobs_encode(in, len, out, sizeof out);
      bad += n != w;
      for (std::size_t i = 0; i < n && i < w; ++i) bad += out[i] != want[i];
      // And back through the stream decoder (words, and 16-byte vectors on the M55), framed by
      // delimiters and fed in two pieces.
      static ql::CobsStreamDecoder<sizeof in> dec;
      static std::uint8_t wire[704];
      wire[0] = 0;
      for (std::size_t i = 0; i < n; ++i) wire[1 + i] = out[i];
      wire[n + 1] = 0;
      ql::CobsStreamDecoder<sizeof in>::Event ev{};
      const std::size_t cut = (n + 2) / 3;
      std::size_t used = dec.feed(wire, cut, ev);
      if (ev == ql::CobsStreamDecoder<sizeof in>::Event::None) used += dec.feed(wire + cut, n + 2 - cut, ev);
      bad += ev != ql::CobsStreamDecoder<sizeof in>::Event::Frame || used != n + 2 || dec.size() != len;
      for (std::size_t i = 0; i < len && i < dec.size(); ++i) bad += dec.data()[i] != in[i];
    }
  }
  QFX_CHECK_EQ(bad, 0);
}

QFX_TEST(golden_frames_encode_to_host_bytes) {
  std::uint8_t w[ql::kMaxWireSize];
  std::size_t n = ql::encode(ql::golden::sensor_frame(), ql::golden::kSensorSeq, w, sizeof w);
  QFX_CHECK_EQ(n, ql::golden::kSensorWireSize);
  QFX_CHECK_EQ(ql::crc32(w, n), ql::golden::kSensorWireCrc);
  n = ql::encode(ql::golden::actuation_frame(), ql::golden::kActuationSeq, w, sizeof w);
  QFX_CHECK_EQ(n, ql::golden::kActuationWireSize);
  QFX_CHECK_EQ(ql::crc32(w, n), ql::golden::kActuationWireCrc);
}

QFX_TEST(decode_round_trip_and_every_bit_flip_rejected) {
  std::uint8_t w[ql::kMaxWireSize];
  const ql::SensorFrame f = ql::golden::sensor_frame();
  const std::size_t n = ql::encode(f, 7, w, sizeof w);
  ql::FrameDecoder dec;
  int frames = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (dec.push(w[i]) == ql::FrameDecoder::Result::Frame) {
      ++frames;
      ql::SensorFrame g;
      QFX_CHECK(ql::decode_body(dec.frame().body, dec.frame().body_size, g));
      QFX_CHECK(g.tick == f.tick && g.sensors.q_rad == f.sensors.q_rad && g.commands.vx_mps == f.commands.vx_mps);
    }
  }
  QFX_CHECK_EQ(frames, 1);
  int accepted = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      ql::FrameDecoder d;
      w[i] = static_cast<std::uint8_t>(w[i] ^ (1u << bit));
      for (std::size_t k = 0; k < n; ++k)
        if (d.push(w[k]) == ql::FrameDecoder::Result::Frame) ++accepted;
      w[i] = static_cast<std::uint8_t>(w[i] ^ (1u << bit));
    }
  }
  QFX_CHECK_EQ(accepted, 0);
}

QFX_TEST(loop_watchdog_damping_and_recovery) {
  fw::Sensors s;
  s.q_rad = fw::kGo1.default_q_rad;
  std::uint32_t tick = 0;
  for (int i = 0; i < 4; ++i) period(++tick, &s);
  QFX_CHECK(g_loop.mode() == ql::SafetyMode::Run);
  period(++tick, nullptr);
  QFX_CHECK(g_loop.mode() == ql::SafetyMode::Hold);
  period(++tick, nullptr);
  QFX_CHECK(g_loop.mode() == ql::SafetyMode::Stance);
  period(++tick, &s);  // a short outage: back from the stance
  QFX_CHECK(g_loop.mode() == ql::SafetyMode::Run);
  fw::Sensors bad = s;
  bad.qd_rad_s[4] = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < 5; ++i) period(++tick, &bad);
  QFX_CHECK(g_loop.mode() == ql::SafetyMode::Stance);
  for (int i = 0; i < 5; ++i) period(++tick, &bad);  // beyond the stance: damping
  QFX_CHECK(g_loop.mode() == ql::SafetyMode::Damping);
  for (int i = 0; i < 2; ++i) period(++tick, &s);
  QFX_CHECK(g_loop.mode() == ql::SafetyMode::Run);
  QFX_CHECK_EQ(g_loop.counter(ql::StatusCounter::StanceEntries), 2);
  QFX_CHECK_EQ(g_loop.counter(ql::StatusCounter::StanceRecoveries), 1);
  QFX_CHECK_EQ(g_loop.counter(ql::StatusCounter::DampingEntries), 1);
  QFX_CHECK_EQ(g_loop.counter(ql::StatusCounter::Recoveries), 1);
  QFX_CHECK_EQ(g_loop.counter(ql::StatusCounter::SensorNanRejects), 10);
  QFX_CHECK(!g_loop.supervisor().check_actuation(g_loop.limited_state(), g_loop.last_output().actuation));
  QFX_CHECK_EQ(g_loop.counter(ql::StatusCounter::Periods), tick);
  // Every period answered with an actuation and a telemetry frame.
  ql::FrameDecoder d;
  int act = 0, tel = 0;
  for (std::size_t i = 0; i < g_tx_size; ++i) {
    if (d.push(g_tx[i]) != ql::FrameDecoder::Result::Frame) continue;
    if (d.frame().type == ql::FrameType::Actuation) ++act;
    if (d.frame().type == ql::FrameType::Telemetry) ++tel;
  }
  QFX_CHECK_EQ(act, static_cast<int>(tick));
  QFX_CHECK_EQ(tel, static_cast<int>(tick));
}

// The host's property test on the board (same generator, same cases; the float code of the
// clamps compiles to other instructions here: FMA contraction, the FPU's own rounding).
QFX_TEST(supervisor_limits_hold_for_random_and_adversarial_outputs) {
  const app::Supervisor sup(fw::kGo1);
  quadfx::testing::XorShift r;
  int violations = 0, limited = 0;
  for (int k = 0; k < 20000; ++k) {
    fw::Sensors s;
    fw::Actuation a;
    quadfx::testing::make_case(r, fw::kGo1, k % 8 != 0, s, a);
    const app::ClampCounts n = sup.clamp_actuation(s, a);
    limited += n.clamped > 0;
    if (sup.check_actuation(s, a)) {
      if (violations < 3) quadfx::hal::log_printf("  case %d violates the limits\n", k);
      ++violations;
    }
  }
  QFX_CHECK_EQ(violations, 0);
  QFX_CHECK(limited > 10000);
}

QFX_TEST(the_two_outputs_that_once_broke_the_torque_limit) {
  const app::Supervisor sup(fw::kGo1);
  fw::Sensors s;
  s.q_rad = fw::kGo1.default_q_rad;
  fw::Actuation a;
  sup.damping_actuation(s.q_rad, a);
  for (unsigned j = 0; j < 12; ++j) {  // kp 0, kd 10, qd_des -30: -301 Nm before
    a.kp_nm_rad[j] = 0.0f;
    a.kd_nm_s_rad[j] = 10.0f;
    a.qd_des_rad_s[j] = -30.0f;
  }
  sup.clamp_actuation(s, a);
  QFX_CHECK(!sup.check_actuation(s, a));
  for (unsigned j = 0; j < 12; ++j) {  // q_des pinned at the joint limit, the joint beyond it
    const fw::JointLimits& lim = fw::kGo1.limits[j % 3];
    s.q_rad[j] = lim.q_min_rad - 0.34f;
    s.qd_rad_s[j] = -2.9f * lim.qd_max_rad_s;
    a.q_des_rad[j] = lim.q_min_rad;
    a.kp_nm_rad[j] = 100.0f;
    a.kd_nm_s_rad[j] = 10.0f;
    a.qd_des_rad_s[j] = 0.0f;
  }
  sup.clamp_actuation(s, a);
  QFX_CHECK(!sup.check_actuation(s, a));
}

// The supervisor's per-joint checks four lanes at a time (Helium, on the M55) against the
// same checks joint by joint (the scalar definition; elsewhere both are the scalar code), on
// the property test's cases (NaN, infinities, denormals, values at and beyond the limits),
// before and after the clamps; and check_sensors against the checks in their specified order.
QFX_TEST(supervisor_vector_checks_equal_the_scalar_definition) {
  const app::Supervisor sup(fw::kGo1);
  const app::SafetyConfig& cfg = sup.config();
  quadfx::testing::XorShift r;
  int bad = 0, partial_range = 0, partial_bound = 0, full_bound = 0, sensor_ok = 0, sensor_bad = 0;
  for (int k = 0; k < 20000; ++k) {
    fw::Sensors s;
    fw::Actuation a;
    quadfx::testing::make_case(r, fw::kGo1, k % 8 != 0, s, a);
    for (int pass = 0; pass < 2; ++pass) {
      const std::uint32_t range = sup.joints_in_range(a, true), bound = sup.joints_within_torque_bound(s, a, true);
      bad += range != sup.joints_in_range(a, false);
      bad += bound != sup.joints_within_torque_bound(s, a, false);
      partial_range += range != 0xFFFu && range != 0u;
      partial_bound += bound != 0xFFFu && bound != 0u;
      full_bound += bound == 0xFFFu;
      sup.clamp_actuation(s, a);
    }
    // The sensor checks in their specified order: every value finite, then the ranges.
    bool finite = true, in_range = true;
    for (float x : s.projected_gravity) finite &= std::isfinite(x);
    for (float x : s.omega_body_rad_s) finite &= std::isfinite(x), in_range &= std::fabs(x) <= cfg.omega_max_rad_s;
    const auto& g = s.projected_gravity;
    in_range &= std::fabs(std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]) - 1.0f) <= cfg.gravity_norm_tolerance;
    for (unsigned j = 0; j < 12; ++j) {
      const fw::JointLimits& lim = fw::kGo1.limits[j % 3];
      finite &= std::isfinite(s.q_rad[j]) && std::isfinite(s.qd_rad_s[j]);
      in_range &= s.q_rad[j] >= lim.q_min_rad - cfg.q_margin_rad && s.q_rad[j] <= lim.q_max_rad + cfg.q_margin_rad &&
                  std::fabs(s.qd_rad_s[j]) <= cfg.qd_limit_factor * lim.qd_max_rad_s;
    }
    const app::SensorCheck want =
        !finite ? app::SensorCheck::NotFinite : (in_range ? app::SensorCheck::Ok : app::SensorCheck::OutOfRange);
    bad += sup.check_sensors(s) != want;
    (want == app::SensorCheck::Ok ? sensor_ok : sensor_bad) += 1;
  }
  QFX_CHECK_EQ(bad, 0);
  QFX_CHECK(partial_range > 1000 && partial_bound > 1000 && full_bound > 1000);  // both outcomes seen
  QFX_CHECK(sensor_ok > 1000 && sensor_bad > 1000);
}

// The contact schedule of the four feet at once (Helium lanes on the M55) equals operator()
// foot by foot bit for bit: phases over the whole cycle, durations and smoothness values of
// the gaits, the saturated terms (exact 0 and 1) and the exp terms between them.
QFX_TEST(contact_schedule_evaluate_equals_operator_bit_for_bit) {
  int bad = 0, inside = 0;
  for (float smooth : {0.082f, 0.02f, 0.3f}) {
    const fw::ContactSchedule sched(fw::ContactMode::Tanh, smooth);
    for (int d = 0; d < 19; ++d) {
      const float duty = 0.05f + 0.05f * static_cast<float>(d);
      for (int i = 0; i < 1024; ++i) {
        fw::LegVec phi{};
        for (unsigned f = 0; f < 4; ++f)
          phi[f] = static_cast<float>((i * 4 + static_cast<int>(f) * 1031) % 4096) * (1.0f / 4096.0f);
        fw::LegVec c{};
        sched.evaluate(phi, duty, c);
        for (unsigned f = 0; f < 4; ++f) {
          const float want = sched(phi[f], duty);
          bad += std::memcmp(&want, &c[f], sizeof want) != 0;
          inside += want > 0.0f && want < 1.0f;
        }
      }
    }
  }
  QFX_CHECK_EQ(bad, 0);
  QFX_CHECK(inside > 10000);
}

// The phase entries of both network inputs (four lanes at once on the M55) are fw::sin_turns
// of each foot's phase bit for bit, over the cycle in steps of 2^-12 and at its quadrant edges.
QFX_TEST(observation_phase_sines_equal_sin_turns_bit_for_bit) {
  fw::JointVec last{};
  fw::LegVec contact{};
  fw::Sensors s;
  const fw::Commands c;
  int bad = 0;
  for (int i = 0; i < 4096; ++i) {
    fw::LegVec phi{};
    for (unsigned f = 0; f < 4; ++f) phi[f] = static_cast<float>((i + static_cast<int>(f) * 1025) % 4096) * (1.0f / 4096.0f);
    if (i < 8) phi[i % 4] = i < 4 ? 0.99999994f : 0.24999999f;  // just below a turn and a quarter
    const fw::ObservationContext ctx{&last, &phi, &contact, nullptr, nullptr};
    float obs[fw::kPolicyObsSize], in[fw::kEstimatorInputSize];
    fw::build_policy_observation(fw::kGo1, s, c, ctx, obs);
    fw::build_estimator_input(fw::kGo1, s, c, ctx, in);
    for (unsigned f = 0; f < 4; ++f) {
      const float want = fw::sin_turns(phi[f]);
      bad += std::memcmp(&want, &obs[fw::PolicyObsLayout::kPhaseSin + f], sizeof want) != 0;
      bad += std::memcmp(&want, &in[fw::EstimatorInputLayout::kPhaseSin + f], sizeof want) != 0;
    }
  }
  QFX_CHECK_EQ(bad, 0);
}

#if QUADFX_FW_MVE
// fastmath's sin_cos in four lanes equals the scalar one bit for bit over |x| < 200 (every
// quadrant, and the turns where the reduction's integer changes); base_to_yaw_aligned, which
// takes roll and pitch through it, equals the same product on the scalar sin_cos.
QFX_TEST(sin_cos_lanes_and_base_to_yaw_aligned_equal_the_scalar_code) {
  int bad = 0;
  for (int i = -40000; i < 40000; i += 4) {
    alignas(16) float x[4], s[4], c[4];
    for (int l = 0; l < 4; ++l) x[l] = static_cast<float>(i + l) * (199.9f / 40000.0f);
    if (i == 0) x[1] = -0.0f;
    float32x4_t sv, cv;
    fw::lanes::sin_cos(fw::lanes::load(x), sv, cv);
    fw::lanes::store(s, sv);
    fw::lanes::store(c, cv);
    for (int l = 0; l < 4; ++l) {
      float ws, wc;
      fw::sin_cos(x[l], ws, wc);
      const int b = (std::memcmp(&ws, &s[l], 4) != 0) + (std::memcmp(&wc, &c[l], 4) != 0);
      bad += b;
    }
  }
  QFX_CHECK_EQ(bad, 0);
  int bad2 = 0;
  for (int i = 0; i < 2000; ++i) {
    fw::Attitude att;
    att.roll_rad = 0.001f * static_cast<float>(i - 1000);
    att.pitch_rad = 0.0007f * static_cast<float>(1000 - i);
    const fw::Mat3 m = fw::base_to_yaw_aligned(att);
    float sr, cr, sp, cp;
    fw::sin_cos(att.roll_rad, sr, cr);
    fw::sin_cos(att.pitch_rad, sp, cp);
    fw::Mat3 rx, ry;
    rx << 1.0f, 0.0f, 0.0f, 0.0f, cr, -sr, 0.0f, sr, cr;
    ry << cp, 0.0f, sp, 0.0f, 1.0f, 0.0f, -sp, 0.0f, cp;
    const fw::Mat3 w = ry * rx;
    for (int e = 0; e < 9; ++e) {
      const float a = m.data()[e], b = w.data()[e];
      bad2 += std::memcmp(&a, &b, 4) != 0;
    }
  }
  QFX_CHECK_EQ(bad2, 0);
}
#endif

// The gait clock's foot phases (four lanes at once on the M55) are wrap01(g + offset) bit for
// bit: every gait, transitions between them, steps of every size, phases at and near the wrap.
QFX_TEST(gait_clock_phases_equal_wrap01_bit_for_bit) {
  fw::GaitClock clock;
  clock.set_transition_rate(2.0f);
  quadfx::testing::XorShift r;
  int bad = 0, wrapped = 0;
  for (int k = 0; k < 20000; ++k) {
    const auto gait = static_cast<fw::Gait>(r.next() % static_cast<unsigned>(fw::kNumGaits));
    if (k % 500 == 0) clock.reset(k % 1000 == 0 ? 0.99999994f : r.uniform(0.0f, 1.0f), gait);
    clock.advance(r.uniform(0.0f, 5.0f), r.chance(10) ? 0.0f : r.uniform(0.0f, 0.03f), gait);
    for (unsigned f = 0; f < 4; ++f) {
      const float want = fw::wrap01(clock.global_phase() + clock.offsets()[f]);
      bad += std::memcmp(&want, &clock.foot_phase()[f], sizeof want) != 0;
      wrapped += clock.global_phase() + clock.offsets()[f] >= 1.0f;
    }
  }
  QFX_CHECK_EQ(bad, 0);
  QFX_CHECK(wrapped > 10000);
}

// The action clip (vector fast path on the M55): inside the clip range the action is kept bit
// for bit, outside it is clipped and a non-finite value counts as zero. On the M55 also the
// composed target, q_ref + scale a as one fused multiply-add (as the compiler contracts the
// scalar loop there) within the joint range.
QFX_TEST(policy_core_apply_keeps_and_clips_the_action) {
  fw::PolicyCore core(fw::kGo1);
  quadfx::testing::XorShift r;
  int bad = 0;
  for (int k = 0; k < 2000; ++k) {
    float action[fw::kActionSize];
    for (float& x : action) x = r.uniform(-2.99f, 2.99f);
    if (k % 4 == 1) action[r.next() % 12] = r.chance(2) ? 3.5f : -7.0f;
    if (k % 4 == 2) action[r.next() % 12] = std::numeric_limits<float>::quiet_NaN();
    fw::Actuation out;
    core.apply(action, out);
    for (unsigned j = 0; j < 12; ++j) {
      const float a = action[j];
      const float want = (a >= -3.0f && a <= 3.0f) ? a : (!std::isfinite(a) ? 0.0f : (a < 0.0f ? -3.0f : 3.0f));
      bad += std::memcmp(&want, &core.last_action()[j], sizeof want) != 0;
#if QUADFX_FW_MVE
      const fw::JointLimits& lim = fw::kGo1.limits[j % 3];
      const float q = fw::clampf(std::fma(0.25f, want, core.q_ref()[j]), lim.q_min_rad, lim.q_max_rad);
      bad += std::memcmp(&q, &core.q_des()[j], sizeof q) != 0;
#endif
    }
  }
  QFX_CHECK_EQ(bad, 0);
}

int main() { return qfx_test::run_all("link"); }
