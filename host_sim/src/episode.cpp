// One closed-loop episode: World + the controller through the board's control loop
// (LoopBridge) + metrics; and the recording block it shares with the HIL bridge.
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "quadfx/sim/closed_loop.hpp"
#include "quadfx/sim/loop_bridge.hpp"
#include "quadfx/sim/run.hpp"

namespace quadfx::sim {

namespace {
/// The control period as the metrics count it (the float dt rounded to the nanosecond).
double period_s(const RunConfig& c) { return std::round(static_cast<double>(c.world.dt_s) * 1e9) * 1e-9; }
}  // namespace

fw::Commands episode_commands(const RunConfig& config) {
  fw::Commands commands = config.commands;
  if (config.controller_options.com_height_offset_m) {
    commands.com_height_offset_m = *config.controller_options.com_height_offset_m;
  }
  return commands;
}

std::int64_t episode_periods(const RunConfig& config) {
  return static_cast<std::int64_t>(std::llround(config.seconds / period_s(config)));
}

EpisodeRecorder::EpisodeRecorder(const RunConfig& config, const World& world, RunResult& result)
    : config_(&config), result_(&result), metrics_([&config] {
        MetricsConfig m = config.metrics;
        m.fall_height_m = config.world.fall_height_m;
        m.fall_angle_rad = config.world.fall_angle_rad;
        return m;
      }()),
      dt_s_(period_s(config)) {
  result.effective_mu_start = world.truth().effective_mu_under_base;
  result.nominal_height_m = config.world.robot.nominal_base_height_m;
  if (config.record) result.series.reserve(static_cast<std::size_t>(episode_periods(config)));
  if (config.replay_fps > 0.0) {  // the reset pose at t = 0, then one frame every stride periods
    ReplayTrack& track = result.replay;
    track.stride = replay_stride(config.replay_fps, dt_s_);
    track.fps = 1.0 / (dt_s_ * static_cast<double>(track.stride));
    track.values.reserve(replay_channels().size() *
                         static_cast<std::size_t>(episode_periods(config) / track.stride + 2));
    append_replay_frame(track, world.truth(), episode_commands(config), fw::Telemetry{}, link::SafetyMode::Boot,
                        fw::LegVec{});
  }
}

void EpisodeRecorder::add(const GroundTruth& gt, const fw::Commands& commands, const fw::Telemetry& tel,
                          link::SafetyMode mode) {
  metrics_.add(make_sample(gt, commands, tel, dt_s_));
  if (config_->replay_fps > 0.0 && ++result_->replay.periods % result_->replay.stride == 0) {
    fw::LegVec slip{};
    for (int i = 0; i < fw::kNumLegs; ++i) slip[static_cast<std::size_t>(i)] = static_cast<float>(metrics_.stance_slip_cm(i));
    append_replay_frame(result_->replay, gt, commands, tel, mode, slip);
  }
  if (!config_->record) return;
  TimeRecord r;
  r.t_s = gt.time_s;
  r.base_pos_m = gt.base_pos_world_m;
  r.rpy_rad = gt.rpy_rad;
  r.vel_yaw_mps = gt.base_lin_vel_yaw_mps;
  r.wz_rad_s = gt.base_omega_world_rad_s[2];
  r.com_height_offset_m = tel.com_height_offset_m;
  r.effective_mu = gt.effective_mu_under_base;
  r.friction_estimate = tel.friction_estimate;
  r.collisions = gt.num_collisions;
  r.odometry_v_mps = tel.odometry_v_mps;
  for (int i = 0; i < fw::kNumLegs; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    r.foot_phase[iu] = tel.foot_phase[iu];
    r.desired_contact[iu] = tel.desired_contact[iu];
    r.normal_force_n[iu] = gt.feet[iu].normal_force_n;
    r.stance_slip_cm[iu] = static_cast<float>(metrics_.stance_slip_cm(i));
  }
  result_->series.push_back(r);
}

void EpisodeRecorder::finish(const World& world, double wall_s) {
  result_->wall_s = wall_s;
  result_->simulated_s = world.time_s();
  result_->physics_steps = world.physics_steps();
  result_->summary = metrics_.summary();
}

RunResult run_episode(const RunConfig& config) {
  const std::string problem = validate(config);
  if (!problem.empty()) throw std::invalid_argument(problem);

  World world(config.world);
  world.reset(config.reset);
  std::unique_ptr<SimController> owned = make_controller(config.controller, config.controller_options);
  LoopBridge bridge(owned->get(), config.controller_options.robot);
  const fw::Commands commands = episode_commands(config);

  RunResult result;
  result.float_inference = owned->float_inference();
  result.estimates_friction = owned->estimates_friction();
  EpisodeRecorder recorder(config, world, result);
  const std::int64_t periods = episode_periods(config);
  const auto t0 = std::chrono::steady_clock::now();
  run_periods(
      world, periods, [&](std::int64_t, const fw::Sensors& sensors) -> const fw::Actuation& {
        return bridge.step(sensors, commands);
      },
      [&](std::int64_t, const GroundTruth& truth) {
        recorder.add(truth, commands, bridge.telemetry(), bridge.loop().mode());
        return !recorder.should_stop();
      });
  recorder.finish(world, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  result.supervisor_counters = bridge.loop().counters();
  return result;
}

}  // namespace quadfx::sim
