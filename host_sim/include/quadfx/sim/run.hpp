// One closed-loop episode: World + controller + metrics, and its outputs (CSV, JSON, plots).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quadfx/fw/types.hpp"
#include "quadfx/link/protocol.hpp"
#include "quadfx/sim/controllers.hpp"
#include "quadfx/sim/metrics.hpp"
#include "quadfx/sim/replay.hpp"
#include "quadfx/sim/world.hpp"

namespace quadfx::sim {

struct RunConfig {
  WorldConfig world{};
  ResetOptions reset{};
  fw::Commands commands{};
  std::string controller = "reference";
  ControllerOptions controller_options{};
  double seconds = 20.0;
  MetricsConfig metrics{};
  bool stop_on_fall = true;
  bool record = true;  // keep the time series
  double replay_fps = 0.0;  // > 0: record a replay at this frame rate (replay.hpp; must divide the control rate)
};

/// One row of the time series (one control step).
struct TimeRecord {
  double t_s = 0.0;
  Vec3 base_pos_m{};
  Vec3 rpy_rad{};
  Vec3 vel_yaw_mps{};
  float wz_rad_s = 0.0f;
  float com_height_offset_m = 0.0f;
  float effective_mu = 0.0f;  // under the base
  float friction_estimate = 0.0f;
  int collisions = 0;
  fw::LegVec foot_phase{};
  fw::LegVec desired_contact{};
  fw::LegVec normal_force_n{};
  fw::LegVec stance_slip_cm{};  // net slide of the current stance so far, 0 in the air
  std::array<float, 2> odometry_v_mps{};  // the controller's leg odometry (Telemetry)
};

struct RunResult {
  Summary summary{};
  std::vector<TimeRecord> series;
  double simulated_s = 0.0;
  double wall_s = 0.0;
  std::uint64_t physics_steps = 0;
  float effective_mu_start = 0.0f;  // effective coefficient under the robot at t = 0
  float nominal_height_m = 0.0f;    // robot description's nominal base height
  bool float_inference = false;     // the controller ran float networks (--float)
  bool estimates_friction = false;  // the controller has a friction estimate (adaptive):
                                    // summary.friction_estimate_* are its figures
  link::StatusCounters supervisor_counters{};  // the control loop's (board's) counters at the end
  ReplayTrack replay;  // config.replay_fps > 0: the replay frames (encode_replay)
};

/// Validates the config (throws std::invalid_argument naming the problem) and runs it: the
/// controller through the board's control loop and supervisor (LoopBridge, loop_bridge.hpp).
RunResult run_episode(const RunConfig& config);

/// The commands an episode runs under: config.commands with --com-height applied.
fw::Commands episode_commands(const RunConfig& config);
/// Control periods in config.seconds.
std::int64_t episode_periods(const RunConfig& config);

/// Metrics and (config.record) the time series of one episode, one add() per control period:
/// what quadfx-sim run and the HIL bridge record, written once.
class EpisodeRecorder {
 public:
  /// Fills result's start fields (effective mu under the base at t = 0, nominal base height)
  /// from the freshly reset world. `config` and `result` must outlive the recorder.
  EpisodeRecorder(const RunConfig& config, const World& world, RunResult& result);
  /// After World::step(): the truth, the commands the period ran under and the controller's
  /// telemetry of that period, and (for the replay) the supervisor's mode in it.
  void add(const GroundTruth& truth, const fw::Commands& commands, const fw::Telemetry& telemetry,
           link::SafetyMode mode = link::SafetyMode::Run);
  /// The episode should end here (stop_on_fall and the robot has fallen).
  bool should_stop() const noexcept { return config_->stop_on_fall && metrics_.fallen(); }
  /// Summary, simulated time, physics steps and wall time into the result.
  void finish(const World& world, double wall_s);

 private:
  const RunConfig* config_;
  RunResult* result_;
  MetricsAccumulator metrics_;
  double dt_s_;
};

/// Problems with commands / duration, empty when fine.
std::string validate(const RunConfig& config);

/// The summary of a run. "float_inference" is whether float networks ran; for controllers
/// that estimate the friction, "friction_estimate_mean" / "friction_estimate_last" (over the
/// metrics window) and "decision_com_height_offset_m_mean" (the CoM height offset the decision
/// layer chose, mean over the window) -- null for the others.
nlohmann::json summary_json(const RunConfig& config, const RunResult& result);
/// A float as the decimal a person typed (0.08, not 0.07999999821186066): 6 significant digits.
double typed_decimal(float v);
/// The world's friction patches and timed switches, as summary.json and the replay header hold
/// them: ground and effective coefficient of each.
nlohmann::json friction_patches_json(const WorldConfig& world);
nlohmann::json friction_switches_json(const WorldConfig& world);
/// A summary as summary.json holds it: the world-frame figures a person checks first
/// (progress, heading drift, lateral drift), then every other key in name order; indented.
std::string summary_text(const nlohmann::json& summary);
std::string format_summary_table(const RunConfig& config, const RunResult& result);

/// Writes text to path atomically (temporary file in the same folder, then rename).
void write_file_atomic(const std::string& path, const std::string& text);
std::string timeseries_csv(const RunResult& result);

/// Writes DIR/com_height.png, speed.png, foot_slip.png, gait.png with gnuplot from
/// DIR/timeseries.csv. Throws std::runtime_error when gnuplot is missing or fails.
/// What --plot draws beyond the defaults. gait_t0 < gait_t1: the gait diagram's window (s);
/// otherwise 2 s around the first floor change (switch or patch entered), or the 2 s after the
/// skipped start when the floor never changes.
struct PlotOptions {
  double gait_t0_s = -1.0;
  double gait_t1_s = -1.0;
};

/// PNGs of a recorded run into dir: com_height, speed, foot_slip, friction, heading, gait.
/// Throws std::runtime_error (gnuplot missing or failing) or std::invalid_argument (a gait
/// window outside the run).
void write_plots(const std::string& dir, const RunConfig& config, const RunResult& result,
                 const PlotOptions& options = PlotOptions{});

const char* gait_name(fw::Gait gait) noexcept;
bool parse_gait(const std::string& text, fw::Gait& out) noexcept;

/// Parses a command-line value of exactly n numbers separated by ':' (e.g. --patch X0:X1:MU).
/// Throws std::invalid_argument naming the option (`what`), the value and the bad part.
std::vector<double> split_colon_numbers(const std::string& text, const std::string& what, std::size_t n);

}  // namespace quadfx::sim
