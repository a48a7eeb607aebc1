#include "quadfx/sim/metrics.hpp"

#include <algorithm>

#include "quadfx/sim/world.hpp"

namespace quadfx::sim {

void RunningStat::merge(const RunningStat& o) noexcept {
  if (o.n_ == 0) return;
  if (n_ == 0) {
    *this = o;
    return;
  }
  const double n = static_cast<double>(n_ + o.n_);
  const double d = o.mean_ - mean_;
  mean_ += d * static_cast<double>(o.n_) / n;
  m2_ += o.m2_ + d * d * static_cast<double>(n_) * static_cast<double>(o.n_) / n;
  n_ += o.n_;
}

MetricSample make_sample(const GroundTruth& gt, const fw::Commands& cmd, const fw::Telemetry& tel,
                         double dt_s) noexcept {
  MetricSample s;
  s.t_s = gt.time_s;
  s.dt_s = dt_s;
  s.vx_mps = gt.base_lin_vel_yaw_mps[0];
  s.vy_mps = gt.base_lin_vel_yaw_mps[1];
  s.wz_rad_s = gt.base_omega_world_rad_s[2];
  s.vel_world_xy_mps = {gt.base_lin_vel_world_mps[0], gt.base_lin_vel_world_mps[1]};
  s.yaw_rad = gt.rpy_rad[2];
  s.vx_cmd_mps = cmd.vx_mps;
  s.vy_cmd_mps = cmd.vy_mps;
  s.wz_cmd_rad_s = cmd.wz_rad_s;
  s.base_height_m = gt.base_pos_world_m[2];
  s.roll_rad = gt.rpy_rad[0];
  s.pitch_rad = gt.rpy_rad[1];
  for (std::size_t i = 0; i < static_cast<std::size_t>(fw::kNumLegs); ++i) {
    s.foot_normal_force_n[i] = gt.feet[i].normal_force_n;
    s.foot_contact_vel_xy_mps[i] = {gt.feet[i].contact_vel_world_mps[0], gt.feet[i].contact_vel_world_mps[1]};
    s.desired_contact[i] = tel.desired_contact[i];
  }
  s.com_height_offset_m = tel.com_height_offset_m;
  s.friction_estimate = tel.friction_estimate;
  return s;
}

void PathTracker::add(double yaw_rad, double dx_m, double dy_m, double vx_cmd_mps, double vy_cmd_mps,
                      double wz_cmd_rad_s, double dt_s) noexcept {
  const bool first = !started_;
  if (first) {
    started_ = true;
    yaw_start_ = yaw_rad;
    yaw_last_ = yaw_rad;
  }
  constexpr double kPi = 3.14159265358979323846;
  double dyaw = yaw_rad - yaw_last_;
  dyaw -= 2.0 * kPi * std::floor((dyaw + kPi) / (2.0 * kPi));
  yaw_unwrapped_ += dyaw;
  yaw_last_ = yaw_rad;
  if (!first) yaw_cmd_turn_ += wz_cmd_rad_s * dt_s;
  const double v_cmd = std::hypot(vx_cmd_mps, vy_cmd_mps);
  if (v_cmd > 1e-6) {
    const double dir = yaw_start_ + yaw_cmd_turn_ + std::atan2(vy_cmd_mps, vx_cmd_mps);
    const double ux = std::cos(dir), uy = std::sin(dir);
    progress_ += dx_m * ux + dy_m * uy;
    lateral_ += -dx_m * uy + dy_m * ux;
    cmd_distance_ += v_cmd * dt_s;
  }
}

void MetricsAccumulator::add_window(Window& w, const MetricSample& s, const MetricsConfig& cfg) noexcept {
  w.seconds += s.dt_s;
  w.vx.add(s.vx_mps);
  const double ex = s.vx_mps - s.vx_cmd_mps;
  const double ey = s.vy_mps - s.vy_cmd_mps;
  const double ew = s.wz_rad_s - s.wz_cmd_rad_s;
  w.vx_err2.add(ex * ex);
  w.vy_err2.add(ey * ey);
  w.wz_err2.add(ew * ew);
  w.com_offset.add(s.com_height_offset_m);
  w.height.add(s.base_height_m);
  w.friction.add(s.friction_estimate);
  w.friction_last = s.friction_estimate;
  w.roll.add(s.roll_rad);
  w.pitch.add(s.pitch_rad);
  w.path.add(s.yaw_rad, s.vel_world_xy_mps[0] * s.dt_s, s.vel_world_xy_mps[1] * s.dt_s, s.vx_cmd_mps,
             s.vy_cmd_mps, s.wz_cmd_rad_s, s.dt_s);
  for (std::size_t i = 0; i < static_cast<std::size_t>(fw::kNumLegs); ++i) {
    const bool measured = s.foot_normal_force_n[i] > cfg.contact_force_threshold_n;
    const bool desired = s.desired_contact[i] > cfg.desired_contact_threshold;
    w.agree += measured == desired ? 1u : 0u;
    ++w.pairs;
  }
}

void MetricsAccumulator::add(const MetricSample& s) noexcept {
  // A sample stands for (t - dt, t]: the one at t = skip_s is still inside the skipped part.
  const bool in_window = cfg_.skip_s <= 0.0 || s.t_s > cfg_.skip_s + 1e-9;
  if (in_window) window_.path.continue_frame(all_.path);  // before all_ takes this sample
  add_window(all_, s, cfg_);
  if (in_window) add_window(window_, s, cfg_);

  for (std::size_t i = 0; i < static_cast<std::size_t>(fw::kNumLegs); ++i) {
    Stance& st = stance_[i];
    const bool contact = s.foot_normal_force_n[i] > cfg_.contact_force_threshold_n;
    if (contact) {
      if (!st.active) st = Stance{true, in_window, 0.0, 0.0, 0.0};
      const double vx = s.foot_contact_vel_xy_mps[i][0];
      const double vy = s.foot_contact_vel_xy_mps[i][1];
      st.dx += vx * s.dt_s;
      st.dy += vy * s.dt_s;
      st.path += std::sqrt(vx * vx + vy * vy) * s.dt_s;
    } else if (st.active) {
      if (st.counts) {
        slip_cm_.add(100.0 * std::sqrt(st.dx * st.dx + st.dy * st.dy));
        slip_path_cm_.add(100.0 * st.path);
      }
      st.active = false;
    }
  }

  for (std::size_t i = 0; i < static_cast<std::size_t>(fw::kNumLegs); ++i) {
    TouchdownClock& c = touchdown_[i];
    const bool contact = s.foot_normal_force_n[i] > cfg_.contact_force_threshold_n;
    const bool desired = s.desired_contact[i] > cfg_.desired_contact_threshold;
    if (desired && !c.desired_prev) {  // the schedule's touchdown
      if (c.last_rise_s >= 0.0) c.period_s = s.t_s - c.last_rise_s;
      c.last_rise_s = s.t_s;
      if (c.measured_s >= 0.0 && s.t_s - c.measured_s <= c.early_window_s()) {
        add_touchdown_lag(i, c.measured_s - s.t_s, in_window);  // landed early
        c.scheduled_s = -1.0;
      } else {
        c.scheduled_s = s.t_s;  // a scheduled touchdown still unpaired is dropped
      }
      c.measured_s = -1.0;
    }
    if (contact && !c.contact_prev && c.air_s >= kTouchdownMinAirS) {  // a measured touchdown
      if (c.scheduled_s >= 0.0 && s.t_s - c.scheduled_s <= c.late_window_s()) {
        add_touchdown_lag(i, s.t_s - c.scheduled_s, in_window);
        c.scheduled_s = -1.0;
      } else {
        // Nearer the next scheduled touchdown than the unpaired one: early for the next.
        c.scheduled_s = -1.0;
        c.measured_s = s.t_s;
      }
    }
    c.air_s = contact ? 0.0 : c.air_s + s.dt_s;
    c.desired_prev = desired;
    c.contact_prev = contact;
  }

  const bool fallen = is_fallen(s.base_height_m, s.roll_rad, s.pitch_rad, cfg_);
  if (fallen && !fallen_) {
    ++falls_;
    if (first_fall_s_ < 0.0) first_fall_s_ = s.t_s;
  }
  fallen_ = fallen;
}

void MetricsAccumulator::add_touchdown_lag(std::size_t leg, double lag_s, bool in_window) noexcept {
  if (!in_window) return;
  const double ms = 1000.0 * lag_s;
  touchdown_lag_ms_.add(ms);
  touchdown_lag_foot_ms_[leg].add(ms);
  const int bin = static_cast<int>(std::floor(ms)) - kLagBinMin;
  ++lag_hist_[static_cast<std::size_t>(std::clamp(bin, 0, kLagBins - 1))];
  const int abs_bin = static_cast<int>(std::floor(std::fabs(ms)));
  ++abs_lag_hist_[static_cast<std::size_t>(std::clamp(abs_bin, 0, kLagBins - 1))];
}

Summary MetricsAccumulator::summary() const noexcept {
  const Window& w = window_.vx.count() > 0 ? window_ : all_;
  Summary out;
  out.window_reached = window_.vx.count() > 0;
  out.evaluated_s = w.seconds;
  out.speed_mps = w.vx.mean();
  out.vx_error_rms_mps = std::sqrt(w.vx_err2.mean());
  out.vy_error_rms_mps = std::sqrt(w.vy_err2.mean());
  out.yaw_rate_error_rms_rad_s = std::sqrt(w.wz_err2.mean());
  out.slip_cm_mean = slip_cm_.mean();
  out.slip_cm_std = slip_cm_.stddev();
  out.slip_path_cm_mean = slip_path_cm_.mean();
  out.slip_path_cm_std = slip_path_cm_.stddev();
  out.stances = slip_cm_.count();
  out.com_height_change_m = w.com_offset.mean();
  out.base_height_mean_m = w.height.mean();
  out.base_height_commanded_m = static_cast<double>(cfg_.nominal_base_height_m) + w.com_offset.mean();
  out.base_height_error_m = out.base_height_mean_m - out.base_height_commanded_m;
  out.progress_m = w.path.progress_m();
  out.commanded_distance_m = w.path.commanded_distance_m();
  out.progress_pct = out.commanded_distance_m > 1e-9 ? 100.0 * out.progress_m / out.commanded_distance_m : 0.0;
  out.lateral_drift_m = w.path.lateral_m();
  out.heading_drift_deg = w.path.heading_drift_deg();
  out.heading_drift_abs_deg = std::fabs(out.heading_drift_deg);
  out.yaw_rate_mean_rad_s = w.seconds > 0.0 ? w.path.yaw_change_rad() / w.seconds : 0.0;
  out.roll_rms_deg = w.roll.rms_deg();
  out.roll_abs_max_deg = w.roll.abs_max_deg();
  out.pitch_rms_deg = w.pitch.rms_deg();
  out.pitch_abs_max_deg = w.pitch.abs_max_deg();
  out.contact_agreement = w.pairs ? static_cast<double>(w.agree) / static_cast<double>(w.pairs) : 0.0;
  out.touchdowns = touchdown_lag_ms_.count();
  out.touchdown_lag_mean_ms = touchdown_lag_ms_.mean();
  for (std::size_t i = 0; i < touchdown_lag_foot_ms_.size(); ++i) {
    out.touchdowns_foot[i] = touchdown_lag_foot_ms_[i].count();
    out.touchdown_lag_foot_mean_ms[i] = touchdown_lag_foot_ms_[i].mean();
  }
  if (out.touchdowns > 0) {  // the upper edge of the bin that holds the 95th percentile
    const auto need = static_cast<std::uint64_t>(std::ceil(0.95 * static_cast<double>(out.touchdowns)));
    auto p95_edge = [need](const std::array<std::uint32_t, kLagBins>& hist, int bin_min) {
      std::uint64_t seen = 0;
      for (int b = 0; b < kLagBins; ++b) {
        seen += hist[static_cast<std::size_t>(b)];
        if (seen >= need) return static_cast<double>(b + bin_min + 1);
      }
      return static_cast<double>(kLagBins + bin_min);
    };
    out.touchdown_lag_p95_ms = p95_edge(lag_hist_, kLagBinMin);
    out.touchdown_lag_abs_p95_ms = p95_edge(abs_lag_hist_, 0);
  }
  out.falls = falls_;
  out.first_fall_s = first_fall_s_;
  out.friction_estimate_mean = w.friction.mean();
  out.friction_estimate_last = w.friction_last;
  return out;
}



namespace {
// Figures pooled as the mean of the runs, weighted by their evaluated time.
constexpr double Summary::*kTimeWeighted[] = {
    &Summary::speed_mps,          &Summary::com_height_change_m,     &Summary::contact_agreement,
    &Summary::base_height_mean_m, &Summary::base_height_commanded_m, &Summary::progress_m,
    &Summary::commanded_distance_m, &Summary::progress_pct,          &Summary::lateral_drift_m,
    &Summary::heading_drift_deg,  &Summary::heading_drift_abs_deg,   &Summary::friction_estimate_mean,
    &Summary::friction_estimate_last, &Summary::touchdown_lag_mean_ms, &Summary::yaw_rate_mean_rad_s};
// RMS figures, pooled as the root of the time-weighted mean of their squares.
constexpr double Summary::*kTimeWeightedRms[] = {&Summary::vx_error_rms_mps, &Summary::vy_error_rms_mps,
                                                 &Summary::yaw_rate_error_rms_rad_s, &Summary::roll_rms_deg,
                                                 &Summary::pitch_rms_deg};
}  // namespace

PooledSummary pool_summaries(const Summary* runs, int count) noexcept {
  PooledSummary out;
  out.runs = count;
  if (count <= 0) return out;
  RunningStat slip, path, speed;
  double w_total = 0.0;
  Summary& p = out.pooled;  // the weighted sums are kept in p's own fields until the division
  p.first_fall_s = -1.0;
  for (int i = 0; i < count; ++i) {
    const Summary& s = runs[i];
    slip.merge(RunningStat::from(s.stances, s.slip_cm_mean, s.slip_cm_std));
    path.merge(RunningStat::from(s.stances, s.slip_path_cm_mean, s.slip_path_cm_std));
    speed.add(s.speed_mps);
    const double w = s.evaluated_s > 0.0 ? s.evaluated_s : 1.0;
    w_total += w;
    for (double Summary::*f : kTimeWeighted) p.*f += w * (s.*f);
    for (double Summary::*f : kTimeWeightedRms) p.*f += w * (s.*f) * (s.*f);
    out.heading_drift_abs_max_deg = std::max(out.heading_drift_abs_max_deg, s.heading_drift_abs_deg);
    out.lateral_drift_abs_max_m = std::max(out.lateral_drift_abs_max_m, std::fabs(s.lateral_drift_m));
    out.progress_pct_min = i == 0 ? s.progress_pct : std::min(out.progress_pct_min, s.progress_pct);
    p.roll_abs_max_deg = std::max(p.roll_abs_max_deg, s.roll_abs_max_deg);
    p.pitch_abs_max_deg = std::max(p.pitch_abs_max_deg, s.pitch_abs_max_deg);
    p.evaluated_s += s.evaluated_s;
    p.window_reached = p.window_reached && s.window_reached;
    p.touchdowns += s.touchdowns;
    for (std::size_t f = 0; f < p.touchdowns_foot.size(); ++f) {  // weighted by touchdowns, divided below
      p.touchdowns_foot[f] += s.touchdowns_foot[f];
      p.touchdown_lag_foot_mean_ms[f] += static_cast<double>(s.touchdowns_foot[f]) * s.touchdown_lag_foot_mean_ms[f];
    }
    p.touchdown_lag_p95_ms = i == 0 ? s.touchdown_lag_p95_ms : std::max(p.touchdown_lag_p95_ms, s.touchdown_lag_p95_ms);
    p.touchdown_lag_abs_p95_ms =
        i == 0 ? s.touchdown_lag_abs_p95_ms : std::max(p.touchdown_lag_abs_p95_ms, s.touchdown_lag_abs_p95_ms);
    p.falls += s.falls;
    if (s.first_fall_s >= 0.0 && (p.first_fall_s < 0.0 || s.first_fall_s < p.first_fall_s)) p.first_fall_s = s.first_fall_s;
  }
  for (double Summary::*f : kTimeWeighted) p.*f /= w_total;
  for (double Summary::*f : kTimeWeightedRms) p.*f = std::sqrt(p.*f / w_total);
  p.base_height_error_m = p.base_height_mean_m - p.base_height_commanded_m;
  for (std::size_t f = 0; f < p.touchdowns_foot.size(); ++f) {
    if (p.touchdowns_foot[f] > 0) p.touchdown_lag_foot_mean_ms[f] /= static_cast<double>(p.touchdowns_foot[f]);
  }
  p.slip_cm_mean = slip.mean();
  p.slip_cm_std = slip.stddev();
  p.slip_path_cm_mean = path.mean();
  p.slip_path_cm_std = path.stddev();
  p.stances = slip.count();
  out.speed_std_over_runs_mps = speed.stddev();
  return out;
}

}  // namespace quadfx::sim
