#include "quadfx/train/locomotion_env.hpp"

#include <algorithm>
#include <chrono>
#include <optional>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "quadfx/app/control_loop.hpp"
#include "quadfx/fw/foothold.hpp"
#include "quadfx/fw/policy_controller.hpp"
#include "quadfx/sim/closed_loop.hpp"
#include "quadfx/sim/controllers.hpp"
#include "quadfx/train/reward_terms.hpp"
#include "locomotion_instance.hpp"

namespace quadfx::train {

namespace {

constexpr int kMinAirSteps = 4;  // control steps out of contact before a new touchdown counts
constexpr float kTouchdownLagUnitS = 0.01f;  // the touchdown-timing term's unit (reward.hpp)
constexpr float kTouchdownLagCap = 5.0f;     // and its cap per touchdown, in those units

float sq(float x) { return x * x; }

}  // namespace

const std::vector<CommandLevel>& command_curriculum() {
  static const std::vector<CommandLevel> levels = {
      // The reference gait alone falls in most episodes once the CoM is commanded 3 cm or more
      // below nominal (measured with `quadfx-train probe`), so the CoM band opens with the levels.
      // vx_min vx_max vy   wz   f_min f_max trot  mu_min com_min
      {-0.3f, 1.0f, 0.2f, 0.5f, 2.0f, 3.0f, 1.0f, 0.40f, -0.02f},
      {-0.6f, 1.5f, 0.4f, 0.8f, 1.5f, 3.5f, 1.0f, 0.20f, -0.05f},
      {-0.8f, 2.0f, 0.5f, 1.0f, 1.5f, 4.0f, 1.0f, 0.10f, -0.08f},
      {-0.8f, 2.0f, 0.5f, 1.0f, 1.5f, 4.0f, 0.5f, 0.05f, -0.10f},
      {-1.0f, 2.5f, 0.6f, 1.0f, 1.5f, 4.0f, 0.25f, 0.05f, -0.10f},
      {-1.0f, 3.0f, 0.6f, 1.0f, 1.5f, 4.0f, 0.25f, 0.05f, -0.10f},
  };
  return levels;
}

float com_cue_offset(float mu_eff) noexcept {
  if (mu_eff <= 0.1f) return -0.08f;
  if (mu_eff <= 0.3f) return -0.08f + 0.03f * (mu_eff - 0.1f) / 0.2f;
  if (mu_eff <= 0.6f) return -0.05f + 0.05f * (mu_eff - 0.3f) / 0.3f;
  return 0.0f;
}

LocomotionEnv::LocomotionEnv(const LocomotionEnvConfig& config)
    : config_(config), level_(config.start_level), rng_(config.seed) {
  if (config_.num_envs <= 0) throw std::invalid_argument("LocomotionEnv: num_envs must be > 0");
  config_.threads = std::max(1, config_.threads);
  level_ = std::clamp(level_, 0, static_cast<int>(command_curriculum().size()) - 1);
  fw::PolicyConfig pc;  // the firmware's defaults (gains, scale, clip, reference rate)
  pc.reference.contact_mode = config_.contact;
  pc.heading_gain = config_.heading_gain;
  sim::apply_odometry_options(config_.odometry_load_floor_n,
                              config_.odometry_load_loops, pc.reference);
  if (config_.position_gain >= 0.0f) pc.position_gain = config_.position_gain;
  if (config_.position_v_max_along_mps) pc.position_v_max_along_mps = *config_.position_v_max_along_mps;
  std::uniform_real_distribution<float> mass(config_.ranges.added_mass_min_kg,
                                             config_.ranges.added_mass_max_kg);
  envs_.reserve(static_cast<size_t>(config_.num_envs));
  if (config_.first_env < 0) throw std::invalid_argument("LocomotionEnv: first_env must be >= 0");
  for (int i = 0; i < config_.first_env + config_.num_envs; ++i) {  // the envs before first_env only draw
    sim::WorldConfig wc;
    const float dm = mass(rng_);
    wc.robot.trunk.mass_kg += dm;  // the controller keeps the nominal kGo1
    wc.randomisation.motor_strength_min = config_.ranges.motor_strength_min;
    wc.randomisation.motor_strength_max = config_.ranges.motor_strength_max;
    const CommandRanges& R = config_.ranges;
    if (R.latency_max_steps > 0) {
      wc.randomisation.latency_physics_steps = std::uniform_int_distribution<int>(0, R.latency_max_steps)(rng_);
    }
    if (R.sensor_noise_prob > 0.0f && std::uniform_real_distribution<float>(0.0f, 1.0f)(rng_) < R.sensor_noise_prob) {
      wc.randomisation.gyro_noise_rad_s = R.gyro_noise_rad_s;
      wc.randomisation.gravity_noise = R.gravity_noise;
      wc.randomisation.joint_pos_noise_rad = R.joint_pos_noise_rad;
      wc.randomisation.joint_vel_noise_rad_s = R.joint_vel_noise_rad_s;
    }
    if (i < config_.first_env) continue;
    wc.seed = config_.seed * 1000003ULL + static_cast<std::uint64_t>(i);
    const std::string err = sim::validate(wc);
    if (!err.empty()) throw std::invalid_argument("LocomotionEnv: world config: " + err);
    envs_.push_back(std::make_unique<Instance>(wc, pc, wc.seed ^ 0x9e3779b97f4a7c15ULL));
    envs_.back()->added_mass_kg = dm;
  }
}

LocomotionEnv::~LocomotionEnv() = default;

template <class F>
void LocomotionEnv::parallel_for(F&& f) {
  const int n = config_.num_envs;
  const int t = std::min(config_.threads, n);
  if (t <= 1) {
    for (int i = 0; i < n; ++i) f(i);
    return;
  }
  std::vector<std::thread> pool;
  pool.reserve(static_cast<size_t>(t - 1));
  auto slice = [&](int k) {
    const int b = n * k / t, e = n * (k + 1) / t;
    for (int i = b; i < e; ++i) f(i);
  };
  for (int k = 1; k < t; ++k) pool.emplace_back(slice, k);
  slice(0);
  for (auto& th : pool) th.join();
}

float LocomotionEnv::ground_mu_for_effective(sim::CombineMode mode, float mu_eff) {
  if (mode == sim::CombineMode::Multiply) return mu_eff / sim::kFootMaterialMu;
  return std::max(0.0f, 2.0f * mu_eff - sim::kFootMaterialMu);
}

void LocomotionEnv::set_level(int level) {
  level_ = std::clamp(level, 0, static_cast<int>(command_curriculum().size()) - 1);
  iterations_at_level_ = 0;
}

void LocomotionEnv::sample_commands(Instance& e) {
  if (e.fixed_cmd) return;
  const CommandLevel& L = command_curriculum()[static_cast<size_t>(level_)];
  const CommandRanges& R = config_.ranges;
  auto U = [&](float a, float b) { return std::uniform_real_distribution<float>(a, b)(e.rng); };
  fw::Commands c;
  const float trot_prob = config_.trot_prob_override >= 0.0f ? config_.trot_prob_override : L.trot_prob;
  const bool others_allowed = sim::combine_mu(e.floor_mode, e.floor_mu) >= R.other_gait_mu_min;
  if (!others_allowed || U(0.0f, 1.0f) < trot_prob) {
    c.gait = fw::Gait::Trot;
  } else {
    static constexpr fw::Gait others[3] = {fw::Gait::Pronk, fw::Gait::Pace, fw::Gait::Bound};
    c.gait = others[std::uniform_int_distribution<int>(0, 2)(e.rng)];
  }
  const bool trot = c.gait == fw::Gait::Trot;
  const float level_vx_min = R.vx_min > 10.0f ? L.vx_min : R.vx_min;
  const float vx_min = trot ? level_vx_min : std::max(level_vx_min, R.other_gait_vx_min);
  const float vx_max = trot ? L.vx_max : std::min(L.vx_max, R.other_gait_vx_max);
  c.vx_mps = U(vx_min, vx_max);
  c.vy_mps = U(-L.vy_abs, L.vy_abs);
  c.wz_rad_s = U(-L.wz_abs, L.wz_abs);
  if (R.straight_prob > 0.0f && U(0.0f, 1.0f) < R.straight_prob) c.vy_mps = c.wz_rad_s = 0.0f;
  if (U(0.0f, 1.0f) < R.zero_command_prob) c.vx_mps = c.vy_mps = c.wz_rad_s = 0.0f;
  const float f_min = trot ? L.freq_min : std::min(std::max(L.freq_min, R.other_gait_freq_min), L.freq_max);
  c.freq_hz = U(f_min, L.freq_max);
  c.duty = 0.5f;
  const float com_lo = R.com_min_m ? *R.com_min_m : std::max(R.com_offset_min_m, L.com_offset_min_m);
  if (R.com_cue_prob > 0.0f && U(0.0f, 1.0f) < R.com_cue_prob) {
    const float h = com_cue_offset(sim::combine_mu(e.floor_mode, e.floor_mu)) +
                    U(-R.com_cue_noise_m, R.com_cue_noise_m);
    c.com_height_offset_m = std::clamp(h, com_lo, R.com_offset_max_m);
  } else {
    c.com_height_offset_m = U(com_lo, R.com_offset_max_m);
  }
  c.swing_height_m = U(R.swing_min_m, R.swing_max_m);
  c.pitch_rad = 0.0f;
  e.cmd = c;
}

void LocomotionEnv::sample_floor(Instance& e) {
  const CommandLevel& L = command_curriculum()[static_cast<size_t>(level_)];
  auto U = [&](float a, float b) { return std::uniform_real_distribution<float>(a, b)(e.rng); };
  // Effective coefficient uniform in [mu_min, 1.25]; half the envs in each combine mode.
  // `average` cannot go below (0 + 1) / 2, so it is drawn from [max(mu_min, 0.5), 1.25].
  const bool multiply = U(0.0f, 1.0f) < 0.5f;
  const auto mode = multiply ? sim::CombineMode::Multiply : sim::CombineMode::Average;
  const float lo = multiply ? L.mu_eff_min : std::max(L.mu_eff_min, 0.525f);
  // Half the `multiply` floors come from the slippery end (up to low_mu_max): uniform over
  // 0.05 .. 1.25 alone left one env in ten below 0.3, too few to learn the floors the decision
  // layer exists for.
  const bool slippery = multiply && U(0.0f, 1.0f) < config_.ranges.low_mu_prob;
  const float hi = slippery ? std::max(lo, config_.ranges.low_mu_max) : config_.ranges.mu_eff_max;
  const float mu_eff = U(lo, hi);
  e.floor_mode = mode;
  e.floor_mu = ground_mu_for_effective(mode, mu_eff);
}

void LocomotionEnv::reset_instance(Instance& e) {
  auto U = [&](float a, float b) { return std::uniform_real_distribution<float>(a, b)(e.rng); };
  sim::ResetOptions ro;
  ro.yaw_rad = U(-3.14159f, 3.14159f);
  for (auto& q : ro.q_offset_rad) q = U(-0.05f, 0.05f);
  if (!e.fixed_floor) sample_floor(e);
  e.world.reset(ro);
  e.world.set_combine(e.floor_mode);  // reset() restores the config's floor
  e.world.set_mu(e.floor_mu);
  e.qd_prev = e.world.truth().qd_rad_s;
  e.loop->reset();  // Boot; the controller is reset on the way to Run
  e.tick = 0;
  sample_commands(e);
  e.a_prev1.fill(0.0f);
  e.a_prev2.fill(0.0f);
  e.contact_prev.fill(true);
  e.air_steps.fill(0);
  e.step = 0;
  e.max_steps = static_cast<int>(std::lround(config_.episode_s * fw::Rates::kPolicyHz));
  e.next_resample = static_cast<int>(std::lround(config_.resample_s * fw::Rates::kPolicyHz));
  if (!look_ahead(e)) throw std::logic_error("LocomotionEnv: the control loop did not start on a fresh robot");
}

bool LocomotionEnv::look_ahead(Instance& e) {
  // Which period runs the network is the controller's answer (DecimatingController). The
  // observation it builds there exists only inside that period (the supervisor's checks and
  // clamps, then PolicyCore::prepare, which advances the clock): the period is run on the
  // loop and the controller and both are put back.
  if (!e.ctrl.runs_network_next()) return false;
  e.saved_ctrl = e.ctrl;
  e.saved_loop.emplace(*e.loop);
  const std::uint64_t calls = e.seam.calls();
  const fw::Sensors sensors = e.world.sensors();
  e.loop->run_period(sensors, e.cmd, e.tick + 1);
  const bool policy_period = e.seam.calls() != calls;
  e.ctrl = e.saved_ctrl;
  e.loop.emplace(*e.saved_loop);
  if (!policy_period) return false;
  std::copy(e.seam.observation(), e.seam.observation() + fw::kPolicyObsSize, e.obs);
  // The estimator's input as the board's AdaptiveController builds it, just before the
  // observation of the same period, from the commands after the supervisor's clamps.
  fw::Commands c = e.cmd;
  e.loop->supervisor().clamp_commands(c, static_cast<std::uint8_t>(c.gait));
  e.ctrl.core().estimator_input(sensors, c, e.est_in);
  return true;
}

void LocomotionEnv::write_obs(Instance& e, float* obs, float* critic_obs) {
  for (int k = 0; k < fw::kPolicyObsSize; ++k) {
    const float v = e.obs[k];
    obs[k] = std::isfinite(v) ? v : 0.0f;
    critic_obs[k] = obs[k];
  }
  const sim::GroundTruth& gt = e.world.truth();
  float* p = critic_obs + fw::kPolicyObsSize;
  p[0] = gt.base_lin_vel_yaw_mps[0];
  p[1] = gt.base_lin_vel_yaw_mps[1];
  p[2] = gt.base_lin_vel_yaw_mps[2];
  p[3] = gt.base_pos_world_m[2] - fw::kGo1.nominal_base_height_m;
  p[4] = gt.effective_mu_under_base;
  for (int f = 0; f < fw::kNumLegs; ++f) p[5 + f] = gt.feet[f].normal_force_n / 50.0f;
  float s = 0.0f;
  for (float m : gt.motor_strength) s += m;
  p[9] = s / static_cast<float>(fw::kNumJoints);
  p[10] = e.added_mass_kg;
  for (int k = 0; k < kPrivilegedSize; ++k) {
    if (!std::isfinite(p[k])) p[k] = 0.0f;
  }
}

void LocomotionEnv::reset_all(float* obs, float* critic_obs) {
  parallel_for([&](int i) {
    Instance& e = *envs_[static_cast<size_t>(i)];
    reset_instance(e);
    // Stagger episode ends so resets do not come in waves.
    if (config_.stagger_episodes) e.step = std::uniform_int_distribution<int>(0, e.max_steps - 1)(e.rng);
    if (e.metrics) {
      e.metrics->reset();
      e.metrics_open = true;
    }
    write_obs(e, obs + static_cast<size_t>(i) * obs_dim(),
              critic_obs + static_cast<size_t>(i) * critic_obs_dim());
  });
}

void LocomotionEnv::measure_period(Instance& e, StepRecord& rec) {
  const fw::RobotDescription& robot = fw::kGo1;
  const sim::GroundTruth& gt = e.world.truth();
  const float cy = std::cos(gt.rpy_rad[2]), sy = std::sin(gt.rpy_rad[2]);
  const float stance_time = e.cmd.duty / std::max(e.cmd.freq_hz, 0.1f);
  ++rec.periods;
  for (int f = 0; f < fw::kNumLegs; ++f) {
    const sim::FootTruth& ft = gt.feet[f];
    const bool contact = ft.normal_force_n > config_.reward.contact_force_n;
    if (contact) {
      rec.slip_sq += sq(ft.contact_vel_world_mps[0]) + sq(ft.contact_vel_world_mps[1]);
      if (!e.contact_prev[f] && e.air_steps[f] >= kMinAirSteps) {
        // Single touchdown: distance from the commanded Raibert foothold (foothold.hpp,
        // no feedback term), both in the yaw-aligned frame of the base.
        const float dx = ft.pos_world_m[0] - gt.base_pos_world_m[0];
        const float dy = ft.pos_world_m[1] - gt.base_pos_world_m[1];
        const float fx = cy * dx + sy * dy, fy = -sy * dx + cy * dy;
        const fw::FootholdCommand fc{e.cmd.vx_mps, e.cmd.vy_mps, e.cmd.wz_rad_s, stance_time};
        const fw::Vec2f p = fw::commanded_foothold(robot, f, fc);
        rec.touchdown_m += std::hypot(fx - p.x, fy - p.y);
        // Its time against the schedule's touchdown (phase 0; late below 1/2, early above).
        const float phi = e.ctrl.core().reference().clock().foot_phase()[static_cast<size_t>(f)];
        const float lag_s = (phi < 0.5f ? phi : phi - 1.0f) / std::max(e.cmd.freq_hz, 0.1f);
        rec.touchdown_lag += std::min(std::fabs(lag_s) / kTouchdownLagUnitS, kTouchdownLagCap);
      }
      e.air_steps[f] = 0;
    } else {
      ++e.air_steps[f];
      rec.airborne += rec.desired_contact[static_cast<size_t>(f)];
    }
    e.contact_prev[f] = contact;
  }
  if (config_.reward.weight[kRewSwingHeight] != 0.0) {
    // The swing foot's height (sphere bottom over the plane z = 0) against the commanded
    // apex along the schedule's swing, 1 - C_f of this period's schedule (only read through
    // its weight: off, no cosines in the step).
    const fw::ReferenceGait& ref = e.ctrl.core().reference();
    const fw::LegVec& phase = ref.clock().foot_phase();
    const fw::LegVec& c = ref.desired_contact();
    const float duty = std::clamp(e.cmd.duty, 0.05f, 0.95f);
    for (int f = 0; f < fw::kNumLegs; ++f) {
      const size_t k = static_cast<size_t>(f);
      const float s = std::clamp((phase[k] - duty) / (1.0f - duty), 0.0f, 1.0f);
      const float target = e.cmd.swing_height_m * 0.5f * (1.0f - std::cos(2.0f * 3.14159265f * s));
      const float z = gt.feet[k].pos_world_m[2] - robot.foot_radius_m;
      rec.swing_height_sq += (1.0 - c[k]) * sq(z - target);
    }
  }
  for (int j = 0; j < fw::kNumJoints; ++j) {
    const auto& lim = robot.limits[static_cast<size_t>(j % fw::kJointsPerLeg)];
    rec.torque_sq += sq(gt.tau_nm[j] / lim.tau_max_nm);
    const float mid = 0.5f * (lim.q_min_rad + lim.q_max_rad);
    const float half = 0.5f * (lim.q_max_rad - lim.q_min_rad) * 0.95f;  // soft limits
    if (std::fabs(gt.q_rad[j] - mid) > half) rec.joint_limit += 1.0;
  }
  for (int f = 0; f < fw::kNumLegs; ++f) {
    rec.collisions += (gt.thigh_collision[f] ? 1.0 : 0.0) + (gt.calf_collision[f] ? 1.0 : 0.0);
  }
  rec.fallen = rec.fallen || gt.fallen;
  if (e.metrics_open) e.metrics->add(sim::make_sample(gt, e.cmd, e.loop->last_telemetry().telemetry, fw::Rates::kControlDt));
}

void LocomotionEnv::step_instance(Instance& e, const float* action, float* obs, float* critic_obs,
                                  float& reward, std::uint8_t& done, std::uint8_t& time_out) {
  using clock = std::chrono::steady_clock;
  auto seconds_since = [](clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); };
  const auto t_start = clock::now();
  double physics = 0.0, controller = 0.0, reset = 0.0;
  const fw::RobotDescription& robot = fw::kGo1;
  const RewardConfig& rc = config_.reward;
  StepRecord rec;
  rec.commands = e.cmd;
  rec.nominal_base_height_m = robot.nominal_base_height_m;
  rec.policy_step = e.step;

  // The policy step's periods: the controller's network step takes the learner's action at
  // the network call (look_ahead() saw that period run it), the others hold the residual.
  e.seam.set_action(action);
  const std::uint64_t calls = e.seam.calls();
  clock::time_point t_physics{};
  sim::run_periods(
      e.world, fw::Rates::kDecimation,
      [&](std::int64_t, const fw::Sensors& sensors) -> const fw::Actuation& {
        const auto t = clock::now();
        const bool network_period = e.ctrl.runs_network_next() && e.seam.calls() == calls;
        const fw::Actuation& act = e.loop->run_period(sensors, e.cmd, ++e.tick);
        if (network_period) rec.desired_contact = e.ctrl.core().reference().desired_contact();
        controller += seconds_since(t);
        t_physics = clock::now();
        return act;
      },
      [&](std::int64_t, const sim::GroundTruth&) {
        physics += seconds_since(t_physics);
        measure_period(e, rec);
        return true;
      });
  // The learner's action went in once; otherwise the supervisor did not run the controller
  // as planned (a rejected sensor frame, a failsafe mode): the episode ends there.
  bool loop_ok = e.seam.calls() == calls + 1;

  if (config_.reward_shaped_velocity && e.ctrl.core().config().command_accel_mps2 > 0.0f) {
    const fw::Vec2f v = e.ctrl.core().shaped_velocity();
    rec.commands.vx_mps = v.x;
    rec.commands.vy_mps = v.y;
  }
  if (e.ctrl.core().config().position_gain > 0.0f) {
    const fw::Vec2f dv = e.ctrl.core().held_velocity_correction();
    rec.commands.vx_mps += dv.x;
    rec.commands.vy_mps += dv.y;
  }
  // With the heading hold on, the yaw rate the policy sees (and is paid to follow) is the
  // hold's, derived from the heading error each policy step (legged_gym's heading command).
  if (e.ctrl.core().config().heading_gain > 0.0f) rec.commands.wz_rad_s = e.ctrl.core().held_yaw_rate();
  rec.heading_error_rad = e.ctrl.core().heading_error_rad();
  const sim::GroundTruth& gt = e.world.truth();
  rec.base_vel_yaw_mps = gt.base_lin_vel_yaw_mps;
  rec.yaw_rate_rad_s = gt.base_omega_yaw_rad_s[2];
  rec.base_omega_body_rad_s = gt.base_omega_body_rad_s;
  rec.base_height_m = gt.base_pos_world_m[2];
  rec.pitch_rad = gt.rpy_rad[1];
  rec.roll_rad = gt.rpy_rad[0];
  for (std::size_t f = 0; f < static_cast<std::size_t>(fw::kNumLegs); ++f) {
    rec.foot_normal_force_n[f] = gt.feet[f].normal_force_n;
    rec.foot_friction_force_n[f] = gt.feet[f].friction_force_world_n;
    rec.foot_contact_vel_mps[f] = gt.feet[f].contact_vel_world_mps;
  }
  rec.qd_rad_s = gt.qd_rad_s;
  rec.qd_prev_rad_s = e.qd_prev;
  rec.action = e.ctrl.core().last_action();
  rec.action_prev1 = e.a_prev1;
  rec.action_prev2 = e.a_prev2;
  const StepReward sr = reward_terms(rec, rc, robot);
  const RewardTerms& t = sr.terms;
  e.a_prev2 = e.a_prev1;
  e.a_prev1 = rec.action;
  e.qd_prev = gt.qd_rad_s;

  reward = static_cast<float>(t.total(rc));
  for (int k = 0; k < kNumRewardTerms; ++k) e.term_sum[k] += rc.weight[k] * t.raw[k];
  e.steps_logged += 1;
  e.track_raw += t.raw[kRewPlanarVel];
  e.cur_steps += 1;
  e.cur_track += t.raw[kRewPlanarVel];

  ++e.step;
  bool terminated = rec.fallen || !sr.finite || !loop_ok;
  bool timed_out = !terminated && e.step >= e.max_steps;
  if (!terminated && !timed_out) {
    if (e.step >= e.next_resample) {
      sample_commands(e);
      e.next_resample += static_cast<int>(std::lround(config_.resample_s * fw::Rates::kPolicyHz));
    }
    const auto t_look = clock::now();
    loop_ok = look_ahead(e);  // the next observation, from the next period's network call
    controller += seconds_since(t_look);
    terminated = !loop_ok;
  }
  done = (terminated || timed_out) ? 1 : 0;
  time_out = timed_out ? 1 : 0;
  if (done) {
    e.episodes += 1;
    e.cur_episodes += 1;
    if (terminated) {
      e.falls += 1;
      e.cur_falls += 1;
      if (!loop_ok) e.loop_ends += 1;
    }
    e.metrics_open = false;
    const auto t_reset = clock::now();
    reset_instance(e);
    reset = seconds_since(t_reset);
    e.reset_s += reset;
  }
  write_obs(e, obs, critic_obs);
  e.physics_s += physics;
  e.controller_s += controller;
  e.reward_s += seconds_since(t_start) - physics - controller - reset;
}

void LocomotionEnv::step(const float* actions, float* obs, float* critic_obs, float* rewards,
                         std::uint8_t* dones, std::uint8_t* time_outs) {
  parallel_for([&](int i) {
    const size_t s = static_cast<size_t>(i);
    step_instance(*envs_[s], actions + s * act_dim(), obs + s * obs_dim(),
                  critic_obs + s * critic_obs_dim(), rewards[s], dones[s], time_outs[s]);
  });
}

}  // namespace quadfx::train
