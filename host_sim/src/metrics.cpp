#include "quadfx/sim/metrics.hpp"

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

  const bool fallen = is_fallen(s.base_height_m, s.roll_rad, s.pitch_rad, cfg_);
  if (fallen && !fallen_) {
    ++falls_;
    if (first_fall_s_ < 0.0) first_fall_s_ = s.t_s;
  }
  fallen_ = fallen;
}

Summary MetricsAccumulator::summary() const noexcept {
  const Window& w = window_.vx.count() > 0 ? window_ : all_;
  Summary out;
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
  out.contact_agreement = w.pairs ? static_cast<double>(w.agree) / static_cast<double>(w.pairs) : 0.0;
  out.falls = falls_;
  out.first_fall_s = first_fall_s_;
  out.friction_estimate_mean = w.friction.mean();
  out.friction_estimate_last = w.friction_last;
  return out;
}



PooledSummary pool_summaries(const Summary* runs, int count) noexcept {
  PooledSummary out;
  out.runs = count;
  if (count <= 0) return out;
  RunningStat slip, path, speed;
  double w_total = 0.0, speed_w = 0.0, com_w = 0.0, agree_w = 0.0, height_w = 0.0, friction_w = 0.0,
         friction_last_w = 0.0;
  double vx2 = 0.0, vy2 = 0.0, wz2 = 0.0;
  Summary& p = out.pooled;
  p.first_fall_s = -1.0;
  for (int i = 0; i < count; ++i) {
    const Summary& s = runs[i];
    slip.merge(RunningStat::from(s.stances, s.slip_cm_mean, s.slip_cm_std));
    path.merge(RunningStat::from(s.stances, s.slip_path_cm_mean, s.slip_path_cm_std));
    speed.add(s.speed_mps);
    const double w = s.evaluated_s > 0.0 ? s.evaluated_s : 1.0;
    w_total += w;
    speed_w += w * s.speed_mps;
    com_w += w * s.com_height_change_m;
    agree_w += w * s.contact_agreement;
    height_w += w * s.base_height_mean_m;
    friction_w += w * s.friction_estimate_mean;
    friction_last_w += w * s.friction_estimate_last;
    vx2 += w * s.vx_error_rms_mps * s.vx_error_rms_mps;
    vy2 += w * s.vy_error_rms_mps * s.vy_error_rms_mps;
    wz2 += w * s.yaw_rate_error_rms_rad_s * s.yaw_rate_error_rms_rad_s;
    p.evaluated_s += s.evaluated_s;
    p.falls += s.falls;
    if (s.first_fall_s >= 0.0 && (p.first_fall_s < 0.0 || s.first_fall_s < p.first_fall_s)) p.first_fall_s = s.first_fall_s;
  }
  p.speed_mps = speed_w / w_total;
  p.com_height_change_m = com_w / w_total;
  p.contact_agreement = agree_w / w_total;
  p.base_height_mean_m = height_w / w_total;
  p.friction_estimate_mean = friction_w / w_total;
  p.friction_estimate_last = friction_last_w / w_total;
  p.vx_error_rms_mps = std::sqrt(vx2 / w_total);
  p.vy_error_rms_mps = std::sqrt(vy2 / w_total);
  p.yaw_rate_error_rms_rad_s = std::sqrt(wz2 / w_total);
  p.slip_cm_mean = slip.mean();
  p.slip_cm_std = slip.stddev();
  p.slip_path_cm_mean = path.mean();
  p.slip_path_cm_std = path.stddev();
  p.stances = slip.count();
  out.speed_std_over_runs_mps = speed.stddev();
  return out;
}

}  // namespace quadfx::sim
