#include "quadfx/train/locomotion_env.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "quadfx/fw/foothold.hpp"
#include "quadfx/fw/policy_core.hpp"

namespace quadfx::train {

namespace {

constexpr int kDecimation = fw::Rates::kDecimation;
constexpr int kMinAirSteps = 4;  // control steps out of contact before a new touchdown counts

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

struct LocomotionEnv::Instance {
  Instance(const sim::WorldConfig& wc, const fw::PolicyConfig& pc, std::uint64_t seed)
      : world(wc), core(fw::kGo1, pc), rng(seed) {}
  sim::World world;
  fw::PolicyCore core;
  std::mt19937_64 rng;
  fw::Commands cmd{};
  fw::Actuation act{};
  fw::JointVec a_prev1{}, a_prev2{};
  std::array<bool, fw::kNumLegs> contact_prev{};
  std::array<int, fw::kNumLegs> air_steps{};
  int step = 0;            // policy steps into the episode
  int max_steps = 750;
  int next_resample = 250;
  float added_mass_kg = 0.0f;
  bool fixed_cmd = false;    // commands fixed by set_fixed_commands
  bool fixed_floor = false;  // floor fixed by set_floor
  sim::CombineMode floor_mode = sim::CombineMode::Multiply;
  float floor_mu = 1.0f;     // ground material coefficient
  fw::JointVec qd_prev{};    // joint velocities at the previous policy step
  float obs[fw::kPolicyObsSize]{};
  float est_in[fw::kEstimatorInputSize]{};
  // Log accumulators (weighted term sums, steps, episodes, falls, raw tracking kernel).
  std::array<double, kNumRewardTerms> term_sum{};
  double steps_logged = 0, episodes = 0, falls = 0, track_raw = 0;
  double cur_steps = 0, cur_episodes = 0, cur_falls = 0, cur_track = 0;  // curriculum window
};

LocomotionEnv::LocomotionEnv(const LocomotionEnvConfig& config)
    : config_(config), level_(config.start_level), rng_(config.seed) {
  if (config_.num_envs <= 0) throw std::invalid_argument("LocomotionEnv: num_envs must be > 0");
  config_.threads = std::max(1, config_.threads);
  level_ = std::clamp(level_, 0, static_cast<int>(command_curriculum().size()) - 1);
  fw::PolicyConfig pc;  // the firmware's defaults (gains, scale, clip, reference rate)
  pc.reference.contact_mode = config_.contact;
  std::uniform_real_distribution<float> mass(config_.ranges.added_mass_min_kg,
                                             config_.ranges.added_mass_max_kg);
  envs_.reserve(static_cast<size_t>(config_.num_envs));
  for (int i = 0; i < config_.num_envs; ++i) {
    sim::WorldConfig wc;
    const float dm = mass(rng_);
    wc.robot.trunk.mass_kg += dm;  // the controller keeps the nominal kGo1
    wc.randomisation.motor_strength_min = config_.ranges.motor_strength_min;
    wc.randomisation.motor_strength_max = config_.ranges.motor_strength_max;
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
  const float vx_min = trot ? L.vx_min : std::max(L.vx_min, R.other_gait_vx_min);
  const float vx_max = trot ? L.vx_max : std::min(L.vx_max, R.other_gait_vx_max);
  c.vx_mps = U(vx_min, vx_max);
  c.vy_mps = U(-L.vy_abs, L.vy_abs);
  c.wz_rad_s = U(-L.wz_abs, L.wz_abs);
  if (U(0.0f, 1.0f) < R.zero_command_prob) c.vx_mps = c.vy_mps = c.wz_rad_s = 0.0f;
  const float f_min = trot ? L.freq_min : std::min(std::max(L.freq_min, R.other_gait_freq_min), L.freq_max);
  c.freq_hz = U(f_min, L.freq_max);
  c.duty = 0.5f;
  const float com_lo = std::max(R.com_offset_min_m, L.com_offset_min_m);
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
  e.core.reset();
  sample_commands(e);
  e.a_prev1.fill(0.0f);
  e.a_prev2.fill(0.0f);
  e.contact_prev.fill(true);
  e.air_steps.fill(0);
  e.step = 0;
  e.max_steps = static_cast<int>(std::lround(config_.episode_s * fw::Rates::kPolicyHz));
  e.next_resample = static_cast<int>(std::lround(config_.resample_s * fw::Rates::kPolicyHz));
  e.core.estimator_input(e.world.sensors(), e.cmd, e.est_in);
  e.core.prepare(e.world.sensors(), e.cmd, e.obs);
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
    e.step = std::uniform_int_distribution<int>(0, e.max_steps - 1)(e.rng);
    write_obs(e, obs + static_cast<size_t>(i) * obs_dim(),
              critic_obs + static_cast<size_t>(i) * critic_obs_dim());
  });
}

void LocomotionEnv::step_instance(Instance& e, const float* action, float* obs, float* critic_obs,
                                  float& reward, std::uint8_t& done, std::uint8_t& time_out) {
  const fw::RobotDescription& robot = fw::kGo1;
  const RewardConfig& rc = config_.reward;
  e.core.apply(action, e.act);
  const fw::LegVec C = e.core.reference().desired_contact();

  RewardTerms t;
  double slip = 0, torque = 0, touchdown = 0, joint_limit = 0, collision = 0, airborne = 0;
  bool fallen = false;
  const float yaw_cmd_stance = e.cmd.duty / std::max(e.cmd.freq_hz, 0.1f);
  const bool control_rate = e.core.config().reference_at_control_rate;
  for (int k = 0; k < kDecimation; ++k) {
    // As the firmware controllers do: with reference_at_control_rate the reference gait also
    // advances on the control steps between policy steps, under the held residual.
    if (k > 0 && control_rate) e.core.control_step(e.world.sensors(), e.cmd, e.act);
    e.world.apply(e.act);
    e.world.step();
    const sim::GroundTruth& gt = e.world.truth();
    const float cy = std::cos(gt.rpy_rad[2]), sy = std::sin(gt.rpy_rad[2]);
    for (int f = 0; f < fw::kNumLegs; ++f) {
      const sim::FootTruth& ft = gt.feet[f];
      const bool contact = ft.normal_force_n > rc.contact_force_n;
      if (contact) {
        slip += sq(ft.contact_vel_world_mps[0]) + sq(ft.contact_vel_world_mps[1]);
        if (!e.contact_prev[f] && e.air_steps[f] >= kMinAirSteps) {
          // Single touchdown: distance from the commanded Raibert foothold (foothold.hpp,
          // no feedback term), both in the yaw-aligned frame of the base.
          const float dx = ft.pos_world_m[0] - gt.base_pos_world_m[0];
          const float dy = ft.pos_world_m[1] - gt.base_pos_world_m[1];
          const float fx = cy * dx + sy * dy, fy = -sy * dx + cy * dy;
          const fw::FootholdCommand fc{e.cmd.vx_mps, e.cmd.vy_mps, e.cmd.wz_rad_s, yaw_cmd_stance};
          const fw::Vec2f p = fw::commanded_foothold(robot, f, fc);
          touchdown += std::hypot(fx - p.x, fy - p.y);
        }
        e.air_steps[f] = 0;
      } else {
        ++e.air_steps[f];
        airborne += C[f];
      }
      e.contact_prev[f] = contact;
    }
    for (int j = 0; j < fw::kNumJoints; ++j) {
      const auto& lim = robot.limits[static_cast<size_t>(j % fw::kJointsPerLeg)];
      torque += sq(gt.tau_nm[j] / lim.tau_max_nm);
      const float mid = 0.5f * (lim.q_min_rad + lim.q_max_rad);
      const float half = 0.5f * (lim.q_max_rad - lim.q_min_rad) * 0.95f;  // soft limits
      if (std::fabs(gt.q_rad[j] - mid) > half) joint_limit += 1.0;
    }
    for (int f = 0; f < fw::kNumLegs; ++f) {
      collision += (gt.thigh_collision[f] ? 1.0 : 0.0) + (gt.calf_collision[f] ? 1.0 : 0.0);
    }
    fallen = fallen || gt.fallen;
  }
  const double inv = 1.0 / kDecimation;
  const sim::GroundTruth& gt = e.world.truth();
  const auto& v = gt.base_lin_vel_yaw_mps;
  t.raw[kRewPlanarVel] = std::exp(-(sq(v[0] - e.cmd.vx_mps) + sq(v[1] - e.cmd.vy_mps)) / rc.sigma_vel);
  t.raw[kRewYawRate] = std::exp(-sq(gt.base_omega_yaw_rad_s[2] - e.cmd.wz_rad_s) / rc.sigma_yaw);
  const float h_cmd = robot.nominal_base_height_m + e.cmd.com_height_offset_m;
  t.raw[kRewComHeight] = sq(gt.base_pos_world_m[2] - h_cmd);
  t.raw[kRewPitch] = sq(gt.rpy_rad[1] - e.cmd.pitch_rad);
  double swing = 0, stance = 0;
  for (int f = 0; f < fw::kNumLegs; ++f) {
    const sim::FootTruth& ft = gt.feet[f];
    const double f2 = sq(ft.normal_force_n) + sq(ft.friction_force_world_n[0]) +
                      sq(ft.friction_force_world_n[1]) + sq(ft.friction_force_world_n[2]);
    const double v2 = sq(ft.contact_vel_world_mps[0]) + sq(ft.contact_vel_world_mps[1]) +
                      sq(ft.contact_vel_world_mps[2]);
    swing += (1.0 - C[f]) * (1.0 - std::exp(-f2 / rc.sigma_force));
    stance += C[f] * (1.0 - std::exp(-v2 / rc.sigma_foot_vel));
  }
  t.raw[kRewSwingForce] = swing;
  t.raw[kRewStanceVel] = stance;
  t.raw[kRewStanceAirborne] = airborne * inv;
  t.raw[kRewTouchdown] = touchdown;
  t.raw[kRewVerticalVel] = sq(v[2]);
  t.raw[kRewRollPitchRate] = sq(gt.base_omega_body_rad_s[0]) + sq(gt.base_omega_body_rad_s[1]);
  t.raw[kRewFootSlip] = slip * inv;
  t.raw[kRewCollision] = collision * inv;
  t.raw[kRewJointLimit] = joint_limit * inv;
  t.raw[kRewTorque] = torque * inv;
  double qd2 = 0, qdd2 = 0, ar = 0, as2 = 0;
  const fw::JointVec& a = e.core.last_action();
  for (int j = 0; j < fw::kNumJoints; ++j) {
    const auto& lim = robot.limits[static_cast<size_t>(j % fw::kJointsPerLeg)];
    qd2 += sq(gt.qd_rad_s[j] / lim.qd_max_rad_s);
    // legged_gym / walk-these-ways: acceleration over the policy step, (qd - qd_prev) / 0.02 s
    qdd2 += sq((gt.qd_rad_s[j] - e.qd_prev[j]) / fw::Rates::kPolicyDt);
    ar += sq(e.a_prev1[j] - a[j]);
    as2 += sq(e.a_prev2[j] - 2.0f * e.a_prev1[j] + a[j]);
  }
  t.raw[kRewJointVel] = qd2;
  t.raw[kRewJointAcc] = qdd2;
  t.raw[kRewActionRate] = e.step > 0 ? ar : 0.0;
  t.raw[kRewActionSmooth2] = e.step > 1 ? as2 : 0.0;
  t.raw[kRewFall] = fallen ? 1.0 : 0.0;
  e.a_prev2 = e.a_prev1;
  e.a_prev1 = a;
  e.qd_prev = gt.qd_rad_s;

  bool bad = false;
  for (double x : t.raw) bad = bad || !std::isfinite(x);
  if (bad) t.raw.fill(0.0);
  double r = t.total(rc);
  reward = static_cast<float>(r);
  for (int k = 0; k < kNumRewardTerms; ++k) e.term_sum[k] += rc.weight[k] * t.raw[k];
  e.steps_logged += 1;
  e.track_raw += t.raw[kRewPlanarVel];
  e.cur_steps += 1;
  e.cur_track += t.raw[kRewPlanarVel];

  ++e.step;
  const bool terminated = fallen || bad;
  const bool timed_out = !terminated && e.step >= e.max_steps;
  done = (terminated || timed_out) ? 1 : 0;
  time_out = timed_out ? 1 : 0;
  if (done) {
    e.episodes += 1;
    e.cur_episodes += 1;
    if (terminated) {
      e.falls += 1;
      e.cur_falls += 1;
    }
    reset_instance(e);
  } else {
    if (e.step >= e.next_resample) {
      sample_commands(e);
      e.next_resample += static_cast<int>(std::lround(config_.resample_s * fw::Rates::kPolicyHz));
    }
    e.core.estimator_input(e.world.sensors(), e.cmd, e.est_in);
    e.core.prepare(e.world.sensors(), e.cmd, e.obs);
  }
  write_obs(e, obs, critic_obs);
}

void LocomotionEnv::step(const float* actions, float* obs, float* critic_obs, float* rewards,
                         std::uint8_t* dones, std::uint8_t* time_outs) {
  parallel_for([&](int i) {
    const size_t s = static_cast<size_t>(i);
    step_instance(*envs_[s], actions + s * act_dim(), obs + s * obs_dim(),
                  critic_obs + s * critic_obs_dim(), rewards[s], dones[s], time_outs[s]);
  });
}

void LocomotionEnv::anchor_weights(float* w) const {
  for (int i = 0; i < config_.num_envs; ++i) {
    const Instance& e = *envs_[static_cast<size_t>(i)];
    const unsigned bit = 1u << static_cast<unsigned>(e.cmd.gait);
    const bool anchored = (config_.anchor_gaits & bit) != 0 &&
                          sim::combine_mu(e.floor_mode, e.floor_mu) >= config_.anchor_mu_min;
    w[i] = anchored ? 1.0f : 0.0f;
  }
}

LogItems LocomotionEnv::take_log() {
  std::array<double, kNumRewardTerms> sum{};
  double steps = 0, episodes = 0, falls = 0, track = 0;
  for (auto& p : envs_) {
    Instance& e = *p;
    for (int k = 0; k < kNumRewardTerms; ++k) sum[k] += e.term_sum[k];
    steps += e.steps_logged;
    episodes += e.episodes;
    falls += e.falls;
    track += e.track_raw;
    e.term_sum.fill(0.0);
    e.steps_logged = e.episodes = e.falls = e.track_raw = 0;
  }
  LogItems out;
  if (steps <= 0) return out;
  std::array<double, 4> group{};
  double total = 0;
  for (int k = 0; k < kNumRewardTerms; ++k) {
    const double m = sum[k] / steps;
    out.emplace_back(std::string("rew_") + kRewardTerms[k].name, m);
    group[static_cast<size_t>(kRewardTerms[k].group)] += m;
    total += m;
  }
  out.emplace_back("rew_total", total);
  for (int g = 0; g < 4; ++g) {
    out.emplace_back(std::string("grp_") + reward_group_name(static_cast<RewardGroup>(g)), group[g]);
  }
  out.emplace_back("tracking_kernel", track / steps);
  out.emplace_back("fall_rate", episodes > 0 ? falls / episodes : 0.0);
  out.emplace_back("survival_steps", steps / std::max(1.0, falls));  // policy steps per fall
  out.emplace_back("level", level_);
  return out;
}

void LocomotionEnv::on_iteration(int iteration) {
  last_iteration_ = iteration;
  if (!config_.curriculum) return;
  double steps = 0, episodes = 0, falls = 0, track = 0;
  for (auto& p : envs_) {
    steps += p->cur_steps;
    episodes += p->cur_episodes;
    falls += p->cur_falls;
    track += p->cur_track;
  }
  ++iterations_at_level_;
  // Decide over windows of at least min_iterations_per_level iterations.
  if (iterations_at_level_ < config_.min_iterations_per_level || steps <= 0) return;
  const double tracking = track / steps;
  (void)episodes;
  const double survival = steps / std::max(1.0, falls);
  if (tracking > config_.promote_tracking && survival > config_.promote_survival_steps &&
      level_ + 1 < static_cast<int>(command_curriculum().size())) {
    ++level_;
  } else if (level_ > 0 && survival < config_.demote_survival_steps) {
    --level_;  // too hard: back to where the policy can still learn
  }
  // Next window (at the same or the new level).
  iterations_at_level_ = 0;
  for (auto& p : envs_) p->cur_steps = p->cur_episodes = p->cur_falls = p->cur_track = 0;
}

std::string LocomotionEnv::save_state() const {
  std::ostringstream os;
  os << "level " << level_ << " iterations_at_level " << iterations_at_level_ << " seed "
     << config_.seed << " iteration " << last_iteration_;
  return os.str();
}

void LocomotionEnv::load_state(const std::string& state) {
  std::istringstream is(state);
  std::string key;
  int level = level_, at_level = 0, iteration = 0;
  std::uint64_t seed = config_.seed;
  while (is >> key) {
    if (key == "level") is >> level;
    else if (key == "iterations_at_level") is >> at_level;
    else if (key == "seed") is >> seed;
    else if (key == "iteration") is >> iteration;
  }
  set_level(level);
  iterations_at_level_ = at_level;
  // Fresh, reproducible streams after a resume: derived from the seed and the iteration.
  for (size_t i = 0; i < envs_.size(); ++i) {
    envs_[i]->rng.seed(seed * 7919ULL + static_cast<std::uint64_t>(iteration) * 104729ULL + i);
  }
}

const float* LocomotionEnv::estimator_input(int i) const { return envs_[static_cast<size_t>(i)]->est_in; }

float LocomotionEnv::effective_mu(int i) const {
  return envs_[static_cast<size_t>(i)]->world.truth().effective_mu_under_base;
}

void LocomotionEnv::set_floor(int i, sim::CombineMode mode, float mu_ground) {
  Instance& e = *envs_[static_cast<size_t>(i)];
  e.fixed_floor = true;
  e.floor_mode = mode;
  e.floor_mu = mu_ground;
  e.world.set_combine(mode);
  e.world.set_mu(mu_ground);
}

void LocomotionEnv::set_fixed_commands(int i, const fw::Commands& c) {
  Instance& e = *envs_[static_cast<size_t>(i)];
  e.fixed_cmd = true;
  e.cmd = c;
}

const sim::GroundTruth& LocomotionEnv::truth(int i) const {
  return envs_[static_cast<size_t>(i)]->world.truth();
}

const fw::Commands& LocomotionEnv::commands(int i) const { return envs_[static_cast<size_t>(i)]->cmd; }

}  // namespace quadfx::train
