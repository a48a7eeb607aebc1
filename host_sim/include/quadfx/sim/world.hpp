// One simulated robot on one floor: the Bullet side of the controller contract.
//
// A World owns its Bullet objects (btMultiBodyDynamicsWorld, a Go1-class btMultiBody built from
// fw::RobotDescription, a ground plane) and nothing global: many Worlds may live in one process
// and be stepped in parallel from different threads (one thread per World at a time).
//
// Loop, one control period Rates::kControlDt at a time:
//   const fw::Sensors& s = world.sensors();   // what the board sees (IMU, joint encoders)
//   controller.step(s, commands, actuation);
//   world.apply(actuation);                   // latched; PD evaluated at every physics step
//   world.step();                             // config.substeps physics steps of dt / substeps
//   const GroundTruth& gt = world.truth();    // metrics and training only, never the controller
//
// Actuators: tau = strength_j * (kp (q_des - q) + kd (qd_des - qd) + tau_ff), then a linear
// torque-speed envelope (torque in the direction of motion falls from tau_max at rest to 0 at
// qd_max; braking torque keeps tau_max), then |tau| <= tau_max. strength_j is drawn per reset
// from [motor_strength_min, motor_strength_max]; latency delays the applied Actuation by whole
// physics steps.
//
// No allocation in apply() / step() / sensors() / truth().
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "quadfx/fw/robot.hpp"
#include "quadfx/fw/types.hpp"
#include "quadfx/sim/friction.hpp"

namespace quadfx::sim {

using Vec3 = std::array<float, 3>;

/// Domain randomisation and sensor noise; zero / one means off.
struct Randomisation {
  float motor_strength_min = 1.0f;
  float motor_strength_max = 1.0f;
  int latency_physics_steps = 0;  // 0 .. kMaxLatencySteps
  float gyro_noise_rad_s = 0.0f;  // std of additive Gaussian noise on omega_body
  float gravity_noise = 0.0f;     // std on each projected-gravity component (unit vector)
  float joint_pos_noise_rad = 0.0f;
  float joint_vel_noise_rad_s = 0.0f;
  static constexpr int kMaxLatencySteps = 16;
};

/// Collision geometry the robot description does not carry (radii of the limb capsules).
struct LimbCollision {
  float thigh_radius_m = 0.02f;
  float calf_radius_m = 0.012f;
};

struct WorldConfig {
  fw::RobotDescription robot = fw::kGo1;
  LimbCollision limbs{};
  float mu = 1.0f;  // ground material coefficient (before combining with the foot's 1.0)
  CombineMode combine = CombineMode::Average;
  std::vector<FrictionPatch> patches;    // at most FrictionField::kMaxPatches
  std::vector<FrictionSwitch> switches;  // base-mu changes at given times
  float dt_s = fw::Rates::kControlDt;    // one World::step()
  int substeps = 1;                      // physics steps per World::step()
  int solver_iterations = 10;
  bool joint_limits = true;             // btMultiBodyJointLimitConstraint on every joint
  // Skip Bullet's narrow phase of a robot-ground pair that cannot touch this step (empty
  // manifolds, broadphase box well above the floor; src/bullet_ground.hpp). Bit-identical
  // trajectories either way (test World.NarrowPhaseSkipIsBitIdentical); on only saves time.
  bool skip_idle_narrow_phase = true;
  float linear_damping = 0.04f;
  float angular_damping = 0.04f;
  float gravity_mps2 = 9.81f;
  float fall_height_m = 0.12f;  // base origin below this height = fall
  float fall_angle_rad = 1.0f;  // |roll| or |pitch| beyond this = fall
  Randomisation randomisation{};
  std::uint64_t seed = 1;
};

/// Where and how reset() places the robot. Default: default pose, feet on the ground.
struct ResetOptions {
  float x_m = 0.0f;
  float y_m = 0.0f;
  float yaw_rad = 0.0f;
  float roll_rad = 0.0f;
  float pitch_rad = 0.0f;
  float height_offset_m = 0.0f;  // above the height at which the lowest foot touches z = 0
  Vec3 base_lin_vel_world_mps{};
  Vec3 base_omega_world_rad_s{};
  fw::JointVec q_offset_rad{};  // added to the default pose
  fw::JointVec qd_rad_s{};
  float mu = 0.0f;  // > 0: base floor's ground coefficient from now on; else config().mu again
};

/// Per-foot ground truth.
struct FootTruth {
  Vec3 pos_world_m{};           // centre of the foot sphere
  Vec3 contact_vel_world_mps{};  // velocity of the sphere's material point at its bottom
                                 // (zero while the foot rolls without slipping)
  float normal_force_n = 0.0f;   // from the ground, summed over contact points
  Vec3 friction_force_world_n{};
  float effective_mu = 0.0f;  // effective coefficient of the floor under the foot
  bool in_contact = false;    // normal_force_n > 0
};

/// Everything the metrics and the trainer may read. Never passed to a controller.
struct GroundTruth {
  double time_s = 0.0;
  Vec3 base_pos_world_m{};  // trunk origin (hip offsets are measured from it)
  std::array<float, 4> base_quat_wxyz{1.0f, 0.0f, 0.0f, 0.0f};
  Vec3 rpy_rad{};                    // roll, pitch, yaw (z-y-x)
  Vec3 base_lin_vel_world_mps{};     // of the trunk origin
  Vec3 base_lin_vel_yaw_mps{};       // same, in the yaw-aligned frame (x forward on the floor)
  Vec3 base_omega_world_rad_s{};
  Vec3 base_omega_body_rad_s{};
  Vec3 base_omega_yaw_rad_s{};
  std::array<FootTruth, fw::kNumLegs> feet{};
  std::array<bool, fw::kNumLegs> thigh_collision{};  // thigh capsule touches the ground
  std::array<bool, fw::kNumLegs> calf_collision{};   // calf capsule (not the foot) touches it
  bool trunk_collision = false;
  int num_collisions = 0;  // thigh + calf + trunk contacts this step
  int contact_points = 0;  // robot-ground contact points in Bullet's manifolds (diagnostics)
  fw::JointVec q_rad{};
  fw::JointVec qd_rad_s{};
  fw::JointVec qdd_rad_s2{};  // finite difference over the last World::step()
  fw::JointVec tau_nm{};      // torque applied in the last physics step
  fw::JointVec motor_strength{};
  float effective_mu_under_base = 0.0f;
  bool fallen = false;
};

class World {
 public:
  explicit World(const WorldConfig& config);
  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// Default pose (plus options), zero time, new motor strengths, clean contacts, the
  /// configured combine mode and floor (options.mu if > 0), switches re-armed. The sensor
  /// noise stream continues (it is seeded once, at construction). Allocation-free.
  void reset(const ResetOptions& options = {});
  /// Latches the motor command used by the following physics steps.
  void apply(const fw::Actuation& actuation) noexcept;
  /// Advances config().dt_s (config().substeps physics steps), then refreshes sensors and truth.
  void step() noexcept;

  const fw::Sensors& sensors() const noexcept;
  const GroundTruth& truth() const noexcept;

  /// Changes the base floor's ground coefficient now (patches keep theirs).
  void set_mu(float mu) noexcept;
  void set_combine(CombineMode mode) noexcept;
  const FrictionField& friction() const noexcept;

  const WorldConfig& config() const noexcept;
  double time_s() const noexcept;
  std::uint64_t physics_steps() const noexcept;
  /// Base height at which the default pose has its lowest foot on flat ground (m).
  float default_pose_height_m() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Checks a config; returns an empty string when valid, else what is wrong.
std::string validate(const WorldConfig& config);

/// Roll, pitch, yaw (z-y-x convention) of a unit quaternion (w, x, y, z).
Vec3 quat_to_rpy(const std::array<float, 4>& q_wxyz) noexcept;

}  // namespace quadfx::sim
