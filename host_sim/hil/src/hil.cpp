#include "quadfx/hil/hil.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "quadfx/fw/pd.hpp"
#include "quadfx/hil/board.hpp"
#include "quadfx/sim/closed_loop.hpp"
#include "quadfx/sim/run.hpp"
#include "quadfx/sim/world.hpp"

namespace quadfx::hil {

namespace {

std::uint32_t bits(float x) {
  std::uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

/// Reads frames from a board until the Actuation and Telemetry of `tick` have arrived.
class FrameReader {
 public:
  explicit FrameReader(Board& board) : board_(&board) {}

  void await(std::uint32_t tick, int timeout_ms, link::ActuationFrame& act, link::TelemetryFrame& tel) {
    bool have_act = false, have_tel = false;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (!(have_act && have_tel)) {
      while (pos_ < n_ && !(have_act && have_tel)) {
        if (dec_.push(buf_[pos_++]) != link::FrameDecoder::Result::Frame) continue;
        const link::FrameView& f = dec_.frame();
        if (f.type == link::FrameType::Actuation) {
          link::ActuationFrame a;
          link::decode_body(f.body, f.body_size, a);
          if (a.tick == tick) {
            act = a;
            have_act = true;
          }
        } else if (f.type == link::FrameType::Telemetry) {
          link::TelemetryFrame t;
          link::decode_body(f.body, f.body_size, t);
          if (t.tick == tick) {
            tel = t;
            have_tel = true;
          }
        }
      }
      if (have_act && have_tel) break;
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                            deadline - std::chrono::steady_clock::now())
                            .count();
      if (left <= 0) {
        throw std::runtime_error("board " + board_->name() + " did not answer period " + std::to_string(tick) +
                                 " within " + std::to_string(timeout_ms) + " ms");
      }
      n_ = board_->receive(buf_, sizeof buf_, static_cast<int>(left));
      pos_ = 0;
    }
  }
  const link::DecoderCounters& counters() const { return dec_.counters(); }

 private:
  Board* board_;
  link::FrameDecoder dec_{};
  std::uint8_t buf_[4096];
  std::size_t n_ = 0, pos_ = 0;
};

template <std::size_t N>
void compare(const std::array<float, N>& a, const std::array<float, N>& b, bool& differs, double& max_diff) {
  for (std::size_t i = 0; i < N; ++i) {
    if (bits(a[i]) != bits(b[i])) {
      differs = true;
      const double d = std::fabs(static_cast<double>(a[i]) - static_cast<double>(b[i]));
      if (std::isfinite(d) && d > max_diff) max_diff = d;
    }
  }
}

long parse_stack(const std::string& log) {
  const std::regex re("stack_high_water_bytes=([0-9]+)");
  std::smatch m;
  if (std::regex_search(log, m, re)) return std::stol(m[1]);
  return -1;
}

}  // namespace

namespace {
/// A QEMU machine, the cross preset that builds its images, and the board counter's period
/// (the MPS2 boards: SysTick at 25 MHz; netduinoplus2: SysTick at the 168 MHz core clock).
/// netduinoplus2's USART drops the bytes that arrive before the firmware enabled it: its
/// firmware sends a ready byte, which the bridge waits for.
struct QemuBoardKind {
  const char* machine;
  const char* preset;
  double counter_ns_per_tick;
  bool ready_byte;
};
constexpr QemuBoardKind kQemuBoards[] = {
    {"mps2-an386", "cortex-m4", 40.0, false},
    {"mps2-an500", "cortex-m7", 40.0, false},
    {"netduinoplus2", "cortex-m4-stm32", 1e9 / 168e6, true},
};
const QemuBoardKind* qemu_board(const std::string& board) noexcept {
  for (const QemuBoardKind& k : kQemuBoards)
    if (board == k.machine) return &k;
  return nullptr;
}
}  // namespace

double ticks_to_instructions(const std::string& board, int icount_shift) noexcept {
  const QemuBoardKind* k = qemu_board(board);
  return k ? k->counter_ns_per_tick / std::ldexp(1.0, icount_shift) : 0.0;
}

bool is_qemu_board(const std::string& board) noexcept { return qemu_board(board) != nullptr; }

std::string default_firmware_path(const std::string& board, const std::string& controller) {
  const std::string elf = controller == "reference" ? "quadfx-fw-reference.elf" : "quadfx-fw.elf";
  const QemuBoardKind* kind = qemu_board(board);
  if (kind == nullptr) return {};
  const char* preset = kind->preset;
  // The cross preset's build beside this one (build/<host dir>/bin/quadfx-sim ->
  // build/<preset>/bin/<elf>), found from the executable: no source path is compiled in.
  const std::string rel = std::string(preset) + "/bin/" + elf;
  const std::string found = sim::find_near_executable({rel, "build/" + rel});
  if (!found.empty()) return found;
  const std::string exe = sim::executable_dir();
  return (exe.empty() ? std::string(".") : exe) + "/../../" + rel;  // named in the not-found error
}

HilResult run_hil(const HilOptions& o) {
  const std::string problem = sim::validate(o.run);
  if (!problem.empty()) throw std::invalid_argument(problem);
  const FaultConfig& fc = o.faults;
  for (double p : {fc.p_drop, fc.p_corrupt, fc.p_delay}) {
    if (!(p >= 0.0 && p <= 1.0)) throw std::invalid_argument("fault probabilities must be in [0, 1]");
  }
  if (fc.p_drop + fc.p_corrupt + fc.p_delay > 1.0)
    throw std::invalid_argument("drop + corrupt + delay probabilities add up to more than 1");

  if (o.controller != "adaptive" && o.controller != "reference")
    throw std::invalid_argument("unknown controller '" + o.controller + "' (known: adaptive, reference)");
  if (o.controller == "adaptive" && !have_adaptive_controller())
    throw std::invalid_argument("this build has no networks for the adaptive controller: use --controller reference");
  std::unique_ptr<Board> board;
  if (o.board == "host") {
    board = make_host_board(o.controller);
  } else if (is_qemu_board(o.board)) {
    QemuOptions q;
    q.qemu = o.qemu;
    q.machine = o.board;
    q.firmware_elf = o.firmware_elf.empty() ? default_firmware_path(o.board, o.controller) : o.firmware_elf;
    q.icount_shift = o.icount_shift;
    q.log_path = o.board_log_path;
    q.wait_for_ready_byte = qemu_board(o.board)->ready_byte;
    board = make_qemu_board(q);
  } else {
    throw std::invalid_argument("unknown board '" + o.board + "' (known: mps2-an386, mps2-an500, netduinoplus2, host)");
  }
  std::unique_ptr<Board> shadow;
  if (o.shadow && o.board != "host") shadow = make_host_board(o.controller);

  HilResult res;
  res.board_name = board->name();
  res.shadow.enabled = shadow != nullptr;

  sim::World world(o.run.world);
  world.reset(o.run.reset);
  const fw::Commands commands = sim::episode_commands(o.run);
  // The firmware runs its networks in fixed point; its adaptive controller (quadfx-fw) estimates
  // the friction and sends the estimate in its Telemetry frames, the reference one does not.
  res.run.float_inference = false;
  res.run.estimates_friction = o.controller == "adaptive";
  sim::EpisodeRecorder recorder(o.run, world, res.run);  // the same recording as quadfx-sim run
  const double dt = static_cast<double>(o.run.world.dt_s);
  const std::int64_t steps = sim::episode_periods(o.run);

  std::mt19937_64 rng(fc.seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::set<std::uint16_t> corrupted_seqs;
  FrameReader reader(*board);
  std::unique_ptr<FrameReader> shadow_reader = shadow ? std::make_unique<FrameReader>(*shadow) : nullptr;
  std::uint16_t seq = 0;
  std::uint8_t sensor_wire[link::kMaxWireSize], sync_wire[link::kMaxWireSize];
  std::vector<std::uint8_t> wire;
  link::ActuationFrame act, sact;
  link::TelemetryFrame tel, stel;
  bool was_damping = false, was_failsafe = false;

  const auto t_start = std::chrono::steady_clock::now();
  // One period: the Sensor and Sync frames (with the injected faults) to the board, its
  // Actuation and Telemetry back, the checks and statistics; then physics and the recording,
  // exactly as quadfx-sim run (sim::run_periods).
  auto actuate = [&](std::int64_t k, const fw::Sensors& sensors) -> const fw::Actuation& {
    const auto tick = static_cast<std::uint32_t>(k + 1);
    const double t_now = static_cast<double>(k) * dt;
    link::SensorFrame sf;
    sf.tick = tick;
    sf.sensors = sensors;
    sf.commands = commands;
    sf.gait_raw = static_cast<std::uint8_t>(commands.gait);
    if (fc.nan_burst_start_s >= 0.0 && t_now >= fc.nan_burst_start_s &&
        t_now < fc.nan_burst_start_s + fc.nan_burst_duration_s) {
      const float nan = std::numeric_limits<float>::quiet_NaN();
      sf.sensors.projected_gravity.fill(nan);
      sf.sensors.omega_body_rad_s.fill(nan);
      sf.sensors.q_rad.fill(nan);
      sf.sensors.qd_rad_s.fill(nan);
      ++res.faults.nan_frames;
    }
    const std::uint16_t sensor_seq = seq++;
    const std::size_t ns = link::encode(sf, sensor_seq, sensor_wire, sizeof sensor_wire);
    const std::size_t ny = link::encode(link::SyncFrame{tick, 0}, seq++, sync_wire, sizeof sync_wire);
    ++res.faults.sensor_frames;

    wire.clear();
    const double u = uni(rng);
    if (u < fc.p_drop) {
      ++res.faults.dropped;
      wire.insert(wire.end(), sync_wire, sync_wire + ny);
    } else if (u < fc.p_drop + fc.p_corrupt) {
      ++res.faults.corrupted;
      corrupted_seqs.insert(sensor_seq);
      std::vector<std::uint8_t> bad(sensor_wire, sensor_wire + ns);
      const int flips = 1 + static_cast<int>(rng() % 3);
      for (int f = 0; f < flips; ++f) {
        const std::size_t i = rng() % bad.size();
        bad[i] = static_cast<std::uint8_t>(bad[i] ^ (1u << (rng() % 8)));
      }
      wire.insert(wire.end(), bad.begin(), bad.end());
      wire.insert(wire.end(), sync_wire, sync_wire + ny);
    } else if (u < fc.p_drop + fc.p_corrupt + fc.p_delay) {
      ++res.faults.delayed;
      wire.insert(wire.end(), sync_wire, sync_wire + ny);
      wire.insert(wire.end(), sensor_wire, sensor_wire + ns);
    } else {
      wire.insert(wire.end(), sensor_wire, sensor_wire + ns);
      wire.insert(wire.end(), sync_wire, sync_wire + ny);
    }

    board->send(wire.data(), wire.size());
    if (shadow) shadow->send(wire.data(), wire.size());
    reader.await(tick, o.period_timeout_ms, act, tel);

    // ---- checks and statistics
    if ((act.flags & link::kActuationFlagFresh) && corrupted_seqs.count(act.sensor_seq))
      ++res.faults.corrupted_accepted;
    ++res.periods;
    if (act.mode == link::SafetyMode::Damping) {
      ++res.damping_periods;
      res.last_damping_s = t_now;
      was_damping = true;
      res.recovered_after_damping = false;
    } else if (act.mode == link::SafetyMode::Run && was_damping) {
      res.recovered_after_damping = true;
    }
    if (act.mode == link::SafetyMode::Hold) ++res.hold_periods;
    if (act.mode == link::SafetyMode::Stance) ++res.stance_periods;
    if (act.mode == link::SafetyMode::Stance || act.mode == link::SafetyMode::Damping) {
      was_failsafe = true;
      res.recovered_after_failsafe = false;
    } else if (act.mode == link::SafetyMode::Run && was_failsafe) {
      res.recovered_after_failsafe = true;
    }
    {  // the torque the actuation asks of the motors at the true joint state
      const sim::GroundTruth& now = world.truth();
      for (unsigned j = 0; j < static_cast<unsigned>(fw::kNumJoints); ++j) {
        const float tau_max = o.run.world.robot.limits[j % fw::kJointsPerLeg].tau_max_nm;
        const double ratio = std::fabs(fw::pd_torque(act.actuation, j, now.q_rad[j], now.qd_rad_s[j])) / tau_max;
        res.max_torque_bound_ratio = std::max(res.max_torque_bound_ratio, ratio);
        if (ratio > 1.0) ++res.over_limit_joint_periods;
      }
    }
    const bool policy_tick = (act.flags & link::kActuationFlagPolicyTick) != 0;
    StageStats& st = res.stages;
    for (std::size_t i = 0; i < link::kNumStages; ++i) {
      const double v = tel.stages[i];
      if (policy_tick) {
        st.mean_policy[i] += v;
        st.max_policy[i] = std::max(st.max_policy[i], v);
      } else if (act.mode == link::SafetyMode::Run) {
        st.mean_other[i] += v;
        st.max_other[i] = std::max(st.max_other[i], v);
      }
    }
    if (policy_tick) ++st.policy_periods;
    else if (act.mode == link::SafetyMode::Run) ++st.other_periods;

    if (shadow) {
      shadow_reader->await(tick, o.period_timeout_ms, sact, stel);
      ShadowReport& sh = res.shadow;
      ++sh.periods;
      bool d = false;
      compare(act.actuation.q_des_rad, sact.actuation.q_des_rad, d, sh.max_abs_diff[0]);
      compare(act.actuation.qd_des_rad_s, sact.actuation.qd_des_rad_s, d, sh.max_abs_diff[1]);
      compare(act.actuation.kp_nm_rad, sact.actuation.kp_nm_rad, d, sh.max_abs_diff[2]);
      compare(act.actuation.kd_nm_s_rad, sact.actuation.kd_nm_s_rad, d, sh.max_abs_diff[3]);
      compare(act.actuation.tau_ff_nm, sact.actuation.tau_ff_nm, d, sh.max_abs_diff[4]);
      if (d) ++sh.actuation_mismatch_periods;
      if (d && std::getenv("QUADFX_HIL_DEBUG") && sh.actuation_mismatch_periods <= 20) {
        for (int j = 0; j < fw::kNumJoints; ++j)
          std::fprintf(stderr, "tick %u j%d q_des %.9g/%.9g kp %g/%g tau %.9g/%.9g mode %d/%d torque_clamps %u/%u\n", tick, j,
                       act.actuation.q_des_rad[j], sact.actuation.q_des_rad[j], act.actuation.kp_nm_rad[j],
                       sact.actuation.kp_nm_rad[j], act.actuation.tau_ff_nm[j], sact.actuation.tau_ff_nm[j],
                       static_cast<int>(act.mode), static_cast<int>(sact.mode),
                       act.counters[static_cast<std::size_t>(link::StatusCounter::TorqueClamps)],
                       sact.counters[static_cast<std::size_t>(link::StatusCounter::TorqueClamps)]);
      }
      // Clamp counters follow float comparisons at the torque limit: a last-bit difference may
      // clamp on one side only, and the counts then differ for good. Compared apart.
      link::StatusCounters ca = act.counters, cb = sact.counters;
      for (auto which : {link::StatusCounter::TorqueClamps, link::StatusCounter::PositionClamps}) {
        ca[static_cast<std::size_t>(which)] = 0;
        cb[static_cast<std::size_t>(which)] = 0;
      }
      if (act.mode != sact.mode || act.flags != sact.flags || act.sensor_seq != sact.sensor_seq || ca != cb)
        ++sh.status_mismatch_periods;
      sh.torque_clamps_board = act.counters[static_cast<std::size_t>(link::StatusCounter::TorqueClamps)];
      sh.torque_clamps_host = sact.counters[static_cast<std::size_t>(link::StatusCounter::TorqueClamps)];
      if (policy_tick) {
        ++sh.policy_steps;
        const bool same_obs = tel.trace.observation_crc == stel.trace.observation_crc;
        const bool same_est = tel.trace.estimator_input_crc == stel.trace.estimator_input_crc;
        if (!same_obs) ++sh.observation_crc_mismatches;
        if (!same_est) ++sh.estimator_input_crc_mismatches;
        bool ad = false;
        double amax = 0.0;
        compare(tel.trace.action, stel.trace.action, ad, amax);
        sh.max_action_abs_diff = std::max(sh.max_action_abs_diff, amax);
        if (ad) {
          ++sh.action_mismatch_any;
          if (same_obs) ++sh.action_mismatch_same_input;
        }
      }
    }

    return act.actuation;
  };
  sim::run_periods(world, steps, actuate, [&](std::int64_t, const sim::GroundTruth& truth) {
    recorder.add(truth, commands, tel.telemetry, act.mode);
    return !recorder.should_stop();
  });
  res.board_counters = act.counters;
  res.run.supervisor_counters = act.counters;

  // ---- end of session: the board prints its report and exits
  const std::size_t n = link::encode(link::SyncFrame{static_cast<std::uint32_t>(res.periods + 1), link::kSyncFlagStop},
                                     seq++, sync_wire, sizeof sync_wire);
  board->send(sync_wire, n);
  res.board_exit_status = board->finish(10000);
  res.board_log = board->log();
  res.stack_high_water_bytes = parse_stack(res.board_log);

  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  recorder.finish(world, res.wall_s);
  StageStats& st = res.stages;
  for (std::size_t i = 0; i < link::kNumStages; ++i) {
    if (st.policy_periods) st.mean_policy[i] /= static_cast<double>(st.policy_periods);
    if (st.other_periods) st.mean_other[i] /= static_cast<double>(st.other_periods);
  }
  return res;
}

}  // namespace quadfx::hil
