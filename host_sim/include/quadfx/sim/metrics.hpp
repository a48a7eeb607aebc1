// Metrics, defined once (here) and used by quadfx-sim, the trainer and the
// experiment tools.
//
//   speed               mean forward base velocity (yaw-aligned frame) over the evaluation
//                       window: every sample with t > skip_s (the first 2 s are skipped).
//   foot slip           per stance (contact = normal force > 1 N): the horizontal distance the
//                       foot's contact point travels while in contact, in cm, as
//                       |integral of v_xy dt| (net slide; rolling without slipping is 0). The
//                       path length integral |v_xy| dt is reported beside it. Mean +- std over
//                       the stances that start inside the window and end before the run does.
//   CoM height change   the CoM height offset the controller commanded (fw::Telemetry), mean
//                       over the window.
//   contact agreement   fraction of (sample, foot) pairs in the window where measured contact
//                       (normal force > 1 N) equals desired contact (C > 0.5).
//   falls               number of times the base enters the fallen state: base height below
//                       fall_height_m or |roll| or |pitch| above fall_angle_rad.
//   tracking errors     RMS of (v - v_cmd) for vx and vy (yaw frame) and of (w_z - w_z_cmd).
//   CoM height          base_height_mean_m against base_height_commanded_m (nominal + the CoM
//                       offset the controller commanded, mean over the window): a command the
//                       body does not follow shows as base_height_error_m.
//   progress, drift     in the world frame over the window: the commanded path starts at the
//                       base's heading at the run's start (the heading the robot was told to
//                       keep: a controller's heading hold integrates from there too) and turns
//                       at the commanded yaw rate; progress_m is the base's displacement along
//                       it over the window (integral of v_world . d_cmd dt), lateral_drift_m
//                       across it, commanded_distance_m the integral of |v_cmd|;
//                       heading_drift_deg the unwrapped yaw change since the run's start minus
//                       the commanded one, at the window's end. A robot that turns during the
//                       skipped start-up and walks on along the new heading drifts by that
//                       turn; one that turns back does not. Speed in the heading frame hides a
//                       robot that spins on ice; these do not.
//   touchdown lag       per foot, the time from the schedule's touchdown (desired contact rising
//                       through desired_contact_threshold) to the measured one (normal force
//                       rising through contact_force_threshold_n after at least
//                       kTouchdownMinAirS in the air), ms, each measured touchdown paired with
//                       the schedule's nearest one: up to half the foot's schedule period (the
//                       time between its last two scheduled touchdowns) after it, or up to
//                       kTouchdownEarlyS (at most half the period) before it: negative when the
//                       foot lands early.
//                       A foot landing 15 ms early at 4 Hz is -15 ms, not +235 ms after the
//                       previous scheduled touchdown. Mean and 95th percentile (1 ms bins) over
//                       the touchdowns in the window, and the 95th percentile of |lag| (95 % of
//                       the touchdowns land within it of the schedule's, early or late). The
//                       mean per foot too: at a 3 Hz trot the front feet land 15 - 20 ms early
//                       and the rear ones 25 - 30 ms late, and the mean over all four is 6 ms.
//   friction estimate   the decision layer's estimate (fw::Telemetry::friction_estimate), mean
//                       over the window and its value at the window's last sample; 0 for
//                       controllers without an estimator (RunResult says which).
//
// MetricsAccumulator takes one Sample per control step: no allocation, O(1) per sample.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "quadfx/fw/robot.hpp"
#include "quadfx/fw/types.hpp"

namespace quadfx::sim {

struct GroundTruth;

struct MetricsConfig {
  double skip_s = 2.0;
  float contact_force_threshold_n = 1.0f;
  float desired_contact_threshold = 0.5f;
  float fall_height_m = 0.12f;
  float fall_angle_rad = 1.0f;
  float nominal_base_height_m = fw::kGo1.nominal_base_height_m;  // CoM offset 0
};

/// What the metrics read at one control step.
struct MetricSample {
  double t_s = 0.0;
  double dt_s = 0.0;  // duration this sample stands for (the control period)
  float vx_mps = 0.0f;   // base velocity, yaw-aligned frame
  float vy_mps = 0.0f;
  float wz_rad_s = 0.0f;
  std::array<float, 2> vel_world_xy_mps{};  // base velocity, world frame
  float yaw_rad = 0.0f;
  float vx_cmd_mps = 0.0f;
  float vy_cmd_mps = 0.0f;
  float wz_cmd_rad_s = 0.0f;
  float base_height_m = 0.0f;
  float roll_rad = 0.0f;
  float pitch_rad = 0.0f;
  fw::LegVec foot_normal_force_n{};
  std::array<std::array<float, 2>, fw::kNumLegs> foot_contact_vel_xy_mps{};
  fw::LegVec desired_contact{};
  float com_height_offset_m = 0.0f;
  float friction_estimate = 0.0f;  // fw::Telemetry::friction_estimate
};

/// Fills a sample from the simulator's truth and the controller's telemetry.
MetricSample make_sample(const GroundTruth& truth, const fw::Commands& commands,
                         const fw::Telemetry& telemetry, double dt_s) noexcept;

inline constexpr double kDegPerRad = 57.29577951308232;

/// Running mean and standard deviation (Welford), population std.
class RunningStat {
 public:
  void add(double x) noexcept {
    ++n_;
    const double d = x - mean_;
    mean_ += d / static_cast<double>(n_);
    m2_ += d * (x - mean_);
  }
  std::uint64_t count() const noexcept { return n_; }
  double mean() const noexcept { return n_ ? mean_ : 0.0; }
  double stddev() const noexcept { return n_ > 1 ? std::sqrt(m2_ / static_cast<double>(n_)) : 0.0; }
  void merge(const RunningStat& o) noexcept;
  /// Rebuilds a stat from its count, mean and population std (to pool summaries).
  static RunningStat from(std::uint64_t n, double mean, double stddev) noexcept {
    RunningStat r;
    r.n_ = n;
    r.mean_ = n ? mean : 0.0;
    r.m2_ = n ? stddev * stddev * static_cast<double>(n) : 0.0;
    return r;
  }

 private:
  std::uint64_t n_ = 0;
  double mean_ = 0.0;
  double m2_ = 0.0;
};

/// Heading and path against the commanded frame, one step at a time: the frame starts at the
/// first step's measured heading and turns at the commanded yaw rate; progress and lateral drift
/// are the base's displacement along the commanded direction of travel and across it.
/// continue_frame() starts a tracker (an evaluation window) in another's frame: the heading
/// and commanded turn carried over, the displacements from zero.
/// `dx_m, dy_m` is the world-frame displacement the step stands for (velocity x dt, or the
/// change of position between two records).
class PathTracker {
 public:
  void add(double yaw_rad, double dx_m, double dy_m, double vx_cmd_mps, double vy_cmd_mps, double wz_cmd_rad_s,
           double dt_s) noexcept;
  /// Unwrapped yaw change minus the commanded one, deg (signed).
  double heading_drift_deg() const noexcept { return kDegPerRad * (yaw_unwrapped_ - yaw_cmd_turn_); }
  /// Unwrapped yaw change over this tracker's own samples, rad (from where continue_frame() took over).
  double yaw_change_rad() const noexcept { return yaw_unwrapped_ - yaw_unwrapped_begin_; }
  double progress_m() const noexcept { return progress_; }
  double lateral_m() const noexcept { return lateral_; }
  double commanded_distance_m() const noexcept { return cmd_distance_; }
  /// Continues from `run`'s frame and heading (before this tracker's first add()).
  void continue_frame(const PathTracker& run) noexcept {
    if (started_ || !run.started_) return;
    started_ = true;
    yaw_start_ = run.yaw_start_;
    yaw_last_ = run.yaw_last_;
    yaw_unwrapped_ = run.yaw_unwrapped_;
    yaw_unwrapped_begin_ = run.yaw_unwrapped_;
    yaw_cmd_turn_ = run.yaw_cmd_turn_;
  }

 private:
  bool started_ = false;
  double yaw_start_ = 0.0, yaw_last_ = 0.0, yaw_unwrapped_ = 0.0;  // unwrapped: change since the start
  double yaw_unwrapped_begin_ = 0.0;  // yaw_unwrapped_ when this tracker's samples began
  double yaw_cmd_turn_ = 0.0;  // commanded heading change since the start
  double progress_ = 0.0, lateral_ = 0.0, cmd_distance_ = 0.0;
};

/// The feet in the order of every per-foot array here, the time series and the replay.
inline constexpr const char* kFootNames[fw::kNumLegs] = {"FL", "FR", "RL", "RR"};

struct Summary {
  double evaluated_s = 0.0;  // length of the evaluation window actually used
  bool window_reached = true;  // false: no sample after skip_s (the figures are the whole run's)
  double speed_mps = 0.0;
  double vx_error_rms_mps = 0.0;
  double vy_error_rms_mps = 0.0;
  double yaw_rate_error_rms_rad_s = 0.0;
  double slip_cm_mean = 0.0;
  double slip_cm_std = 0.0;
  double slip_path_cm_mean = 0.0;
  double slip_path_cm_std = 0.0;
  std::uint64_t stances = 0;
  double com_height_change_m = 0.0;
  double base_height_mean_m = 0.0;
  double base_height_commanded_m = 0.0;  // nominal + commanded CoM offset, mean over the window
  double base_height_error_m = 0.0;      // base_height_mean_m - base_height_commanded_m
  double progress_m = 0.0;               // world-frame displacement along the commanded path
  double commanded_distance_m = 0.0;     // integral of |v_cmd| over the window
  double progress_pct = 0.0;             // 100 progress / commanded distance (0 when nothing was commanded)
  double lateral_drift_m = 0.0;          // world-frame displacement across the commanded path
  double heading_drift_deg = 0.0;        // unwrapped yaw change minus the commanded one (signed)
  double heading_drift_abs_deg = 0.0;    // |heading_drift_deg| (pooled: mean over runs)
  double yaw_rate_mean_rad_s = 0.0;      // the base's yaw change over the window / its length
  // The body's attitude over the window: a gait that rocks the trunk shows here, not in the
  // tracking figures (pooled: RMS over the runs' time, the worst run's largest).
  double roll_rms_deg = 0.0;
  double roll_abs_max_deg = 0.0;
  double pitch_rms_deg = 0.0;
  double pitch_abs_max_deg = 0.0;
  double contact_agreement = 0.0;
  double touchdown_lag_mean_ms = 0.0;  // measured touchdown after the schedule's (negative: early)
  double touchdown_lag_p95_ms = 0.0;
  double touchdown_lag_abs_p95_ms = 0.0;  // 95 % of the touchdowns within this of the schedule's
  std::uint64_t touchdowns = 0;        // paired touchdowns in the window
  // Per foot (FL, FR, RL, RR): the signed mean lag and the touchdowns it is over. One pair of
  // feet landing early and the other as late cancels in touchdown_lag_mean_ms, not here.
  std::array<double, fw::kNumLegs> touchdown_lag_foot_mean_ms{};
  std::array<std::uint64_t, fw::kNumLegs> touchdowns_foot{};
  /// The foot mean farthest from the schedule (signed; 0 without touchdowns).
  double touchdown_lag_worst_foot_ms() const noexcept {
    double worst = 0.0;
    for (std::size_t i = 0; i < touchdown_lag_foot_mean_ms.size(); ++i) {
      if (touchdowns_foot[i] > 0 && std::fabs(touchdown_lag_foot_mean_ms[i]) > std::fabs(worst)) {
        worst = touchdown_lag_foot_mean_ms[i];
      }
    }
    return worst;
  }
  int falls = 0;
  double first_fall_s = -1.0;  // < 0: never fell
  double friction_estimate_mean = 0.0;  // over the window
  double friction_estimate_last = 0.0;  // at the window's last sample
};

class MetricsAccumulator {
 public:
  explicit MetricsAccumulator(const MetricsConfig& config = {}) noexcept : cfg_(config) {}
  void reset() noexcept { *this = MetricsAccumulator(cfg_); }
  void add(const MetricSample& s) noexcept;
  /// Summary of everything added so far. If no sample reached the evaluation window, the
  /// window-based figures fall back to every sample (evaluated_s says how long that was).
  Summary summary() const noexcept;
  bool fallen() const noexcept { return fallen_; }
  /// Net slide of the current stance of a foot so far (cm); 0 while the foot is in the air.
  double stance_slip_cm(int leg) const noexcept {
    const Stance& st = stance_[static_cast<std::size_t>(leg)];
    return st.active ? 100.0 * std::sqrt(st.dx * st.dx + st.dy * st.dy) : 0.0;
  }
  const MetricsConfig& config() const noexcept { return cfg_; }

 private:
  /// An angle's mean square and largest magnitude over a window.
  struct AngleStat {
    RunningStat sq;
    double abs_max_rad = 0.0;
    void add(float rad) noexcept {
      sq.add(static_cast<double>(rad) * rad);
      abs_max_rad = std::max(abs_max_rad, std::fabs(static_cast<double>(rad)));
    }
    double rms_deg() const noexcept { return kDegPerRad * std::sqrt(sq.mean()); }
    double abs_max_deg() const noexcept { return kDegPerRad * abs_max_rad; }
  };
  struct Window {
    double seconds = 0.0;
    RunningStat vx, vx_err2, vy_err2, wz_err2, com_offset, height, friction;
    AngleStat roll, pitch;
    double friction_last = 0.0;
    PathTracker path;
    std::uint64_t agree = 0, pairs = 0;
  };
  static constexpr double kTouchdownMinAirS = 0.02;
  static constexpr double kTouchdownEarlyS = 0.1;  // the pairing window before a period is known
  /// Touchdown timing of one foot against the schedule's (see "touchdown lag" above).
  struct TouchdownClock {
    bool desired_prev = true, contact_prev = true;
    double air_s = 0.0;               // time in the air so far
    double scheduled_s = -1.0;        // unpaired scheduled touchdown (< 0: none)
    double measured_s = -1.0;         // unpaired measured touchdown (< 0: none)
    double last_rise_s = -1.0;        // the last scheduled touchdown, paired or not (< 0: none)
    double period_s = 0.0;            // between the last two scheduled touchdowns (0: unknown)
    /// How long after a scheduled touchdown a measured one is still its own (none until a
    /// period is known: the first scheduled touchdown only starts the clock), and how long
    /// before it an early one may come (a swing-start scuff of a 2 Hz trot touches down 200 ms
    /// before the next stance: not a touchdown of it).
    double late_window_s() const noexcept { return period_s > 0.0 ? 0.5 * period_s : -1.0; }
    double early_window_s() const noexcept {
      return period_s > 0.0 ? std::min(kTouchdownEarlyS, 0.5 * period_s) : kTouchdownEarlyS;
    }
  };
  static constexpr int kLagBinMin = -400, kLagBins = 800;  // 1 ms bins from -400 ms to +400 ms
  void add_touchdown_lag(std::size_t leg, double lag_s, bool in_window) noexcept;
  struct Stance {
    bool active = false;
    bool counts = false;  // started inside the window
    double dx = 0.0, dy = 0.0, path = 0.0;
  };
  static void add_window(Window& w, const MetricSample& s, const MetricsConfig& cfg) noexcept;
  MetricsConfig cfg_;
  Window all_{}, window_{};
  std::array<Stance, fw::kNumLegs> stance_{};
  std::array<TouchdownClock, fw::kNumLegs> touchdown_{};
  RunningStat touchdown_lag_ms_;
  std::array<RunningStat, fw::kNumLegs> touchdown_lag_foot_ms_{};
  std::array<std::uint32_t, kLagBins> lag_hist_{};
  std::array<std::uint32_t, kLagBins> abs_lag_hist_{};  // |lag|, 1 ms bins from 0
  RunningStat slip_cm_, slip_path_cm_;
  int falls_ = 0;
  bool fallen_ = false;
  double first_fall_s_ = -1.0;
};

/// Pools the summaries of runs that differ only in their seed: slip mean +- std over all
/// stances of all runs, tracking errors as the RMS over all runs, speed / CoM change /
/// contact agreement / base height / friction estimate (mean and last) as the mean of the runs
/// (speed_std_over_runs beside it), progress / drift / base height as the mean of the runs
/// (heading drift: mean of |drift|; the worst run beside it), touchdown lag as the mean of the
/// runs with the worst run's 95th percentile, falls summed, first_fall_s the earliest. Runs are weighted
/// by their evaluated time.
struct PooledSummary {
  Summary pooled{};
  double speed_std_over_runs_mps = 0.0;
  double heading_drift_abs_max_deg = 0.0;  // worst run
  double lateral_drift_abs_max_m = 0.0;
  double progress_pct_min = 0.0;           // worst run
  int runs = 0;
};
PooledSummary pool_summaries(const Summary* summaries, int count) noexcept;

/// The fall rule alone.
inline bool is_fallen(float base_height_m, float roll_rad, float pitch_rad, const MetricsConfig& c) noexcept {
  return base_height_m < c.fall_height_m || std::fabs(roll_rad) > c.fall_angle_rad ||
         std::fabs(pitch_rad) > c.fall_angle_rad;
}

}  // namespace quadfx::sim
