// World: a Go1-class btMultiBody on a ground plane, built from fw::RobotDescription.
#include "quadfx/sim/world.hpp"

#include "bullet_ground.hpp"
#include "quadfx/fw/pd.hpp"

#include <btBulletDynamicsCommon.h>

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

namespace quadfx::sim {
namespace {

// Collision filter groups: the robot collides with the ground only (no self-collision).
constexpr int kGroupRobot = detail::kGroupRobot;
constexpr int kGroupGround = detail::kGroupGround;
// A contact point within this distance of the foot sphere's surface belongs to the foot.
constexpr float kFootContactTolerance_m = 0.0025f;
// Gap between the calf capsule's lowest point and the foot sphere's top, so that every
// contact is either clearly foot or clearly calf.
constexpr float kCalfFootGap_m = 0.005f;

// Bullet's default collision configuration preallocates pools for 4096 manifolds and 4096
// collision algorithms (megabytes per world, and a visible share of a short run's time in
// page faults). One robot on a plane needs a few dozen; pools overflow to the heap if not.
btDefaultCollisionConstructionInfo small_pools() {
  btDefaultCollisionConstructionInfo info;
  info.m_defaultMaxPersistentManifoldPoolSize = 64;
  info.m_defaultMaxCollisionAlgorithmPoolSize = 64;
  return info;
}

// Bullet's multibody world without the motion prediction that only continuous collision
// detection uses. btMultiBodyDynamicsWorld::predictUnconstraintMotion integrates every body's
// pose ahead by one step to set the colliders' interpolation transforms; with no rigid bodies
// and continuous collision off (World::Impl sets m_useContinuous = false) nothing reads them:
// the broadphase boxes come from the current transforms alone, and the pairs with the ground
// plane overlap whatever the boxes are. Bit-identical trajectories (the runs and test
// World.NarrowPhaseSkipIsBitIdentical do not change), one pass over the links less per step.
class MultiBodyWorldWithoutPrediction : public btMultiBodyDynamicsWorld {
 public:
  using btMultiBodyDynamicsWorld::btMultiBodyDynamicsWorld;

 protected:
  void predictUnconstraintMotion(btScalar) override {}
};

btVector3 to_bt(const fw::Vec3f& v) { return btVector3(v.x, v.y, v.z); }
Vec3 to_vec3(const btVector3& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

}  // namespace

Vec3 quat_to_rpy(const std::array<float, 4>& q) noexcept {
  const btQuaternion quat(q[1], q[2], q[3], q[0]);
  btScalar yaw = 0, pitch = 0, roll = 0;
  btMatrix3x3(quat).getEulerZYX(yaw, pitch, roll);
  return {static_cast<float>(roll), static_cast<float>(pitch), static_cast<float>(yaw)};
}

std::string validate(const WorldConfig& c) {
  std::ostringstream err;
  if (!(c.mu > 0.0f)) err << "mu must be > 0 (got " << c.mu << "); ";
  if (!(c.dt_s > 0.0f) || c.dt_s > 0.05f) err << "dt must be in (0, 0.05] s (got " << c.dt_s << "); ";
  if (c.substeps < 1 || c.substeps > 64) err << "substeps must be 1..64 (got " << c.substeps << "); ";
  if (c.solver_iterations < 1 || c.solver_iterations > 1000) {
    err << "solver iterations must be 1..1000 (got " << c.solver_iterations << "); ";
  }
  if (static_cast<int>(c.patches.size()) > FrictionField::kMaxPatches) {
    err << "at most " << FrictionField::kMaxPatches << " friction patches (got " << c.patches.size() << "); ";
  }
  for (std::size_t i = 0; i < c.patches.size(); ++i) {
    const FrictionPatch& p = c.patches[i];
    if (!(p.x_max_m > p.x_min_m)) err << "patch " << i << ": x_max must exceed x_min; ";
    if (!(p.mu > 0.0f)) err << "patch " << i << ": mu must be > 0 (got " << p.mu << "); ";
  }
  for (std::size_t i = 0; i < c.switches.size(); ++i) {
    if (!(c.switches[i].t_s >= 0.0)) err << "switch " << i << ": time must be >= 0; ";
    if (!(c.switches[i].mu > 0.0f)) err << "switch " << i << ": mu must be > 0 (got " << c.switches[i].mu << "); ";
  }
  const Randomisation& r = c.randomisation;
  if (r.latency_physics_steps < 0 || r.latency_physics_steps > Randomisation::kMaxLatencySteps) {
    err << "latency must be 0.." << Randomisation::kMaxLatencySteps << " physics steps; ";
  }
  if (!(r.motor_strength_min > 0.0f) || !(r.motor_strength_max >= r.motor_strength_min)) {
    err << "motor strength range must satisfy 0 < min <= max; ";
  }
  if (r.gyro_noise_rad_s < 0 || r.gravity_noise < 0 || r.joint_pos_noise_rad < 0 || r.joint_vel_noise_rad_s < 0) {
    err << "noise levels must be >= 0; ";
  }
  if (!(c.limbs.thigh_radius_m > 0) || !(c.limbs.calf_radius_m > 0)) err << "limb radii must be > 0; ";
  std::string s = err.str();
  if (s.size() >= 2) s.resize(s.size() - 2);
  return s;
}

struct World::Impl {
  static constexpr int kLinks = fw::kNumJoints;
  static constexpr int kHistory = Randomisation::kMaxLatencySteps + 1;

  WorldConfig cfg;
  FrictionField field;
  std::vector<FrictionSwitch> switches;  // sorted by time
  std::size_t next_switch = 0;

  btDefaultCollisionConfiguration collision_config{small_pools()};
  btCollisionDispatcher dispatcher{&collision_config};
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  MultiBodyWorldWithoutPrediction world{&dispatcher, &broadphase, &solver, &collision_config};

  btStaticPlaneShape ground_shape{btVector3(0, 0, 1), 0};
  btCollisionObject ground;

  std::unique_ptr<btBoxShape> trunk_box;
  std::unique_ptr<btCapsuleShapeZ> thigh_capsule;
  std::unique_ptr<btCapsuleShapeZ> calf_capsule;
  std::unique_ptr<btSphereShape> foot_sphere;
  std::unique_ptr<btCompoundShape> trunk_shape;
  std::array<std::unique_ptr<btCompoundShape>, fw::kNumLegs> thigh_shapes;
  std::array<std::unique_ptr<btCompoundShape>, fw::kNumLegs> calf_shapes;

  std::unique_ptr<btMultiBody> body;
  std::unique_ptr<btMultiBodyLinkCollider> base_collider;
  std::array<std::unique_ptr<btMultiBodyLinkCollider>, kLinks> link_colliders;
  std::array<std::unique_ptr<btMultiBodyJointLimitConstraint>, kLinks> limit_constraints;

  btAlignedObjectArray<btQuaternion> scratch_rot;
  btAlignedObjectArray<btVector3> scratch_pos;
  std::array<btVector3, kLinks + 1> link_omega{};
  std::array<btVector3, kLinks + 1> link_vel{};

  btVector3 trunk_com;                                 // trunk origin -> COM, base frame
  std::array<btVector3, fw::kNumLegs> foot_in_calf{};  // foot centre in the calf COM frame
  float physics_dt = 0.005f;
  double physics_dt_exact = 0.005;  // config dt rounded to whole nanoseconds / substeps

  std::array<fw::Actuation, kHistory> history{};
  int history_pos = 0;
  bool command_seen = false;
  fw::Actuation current{};
  fw::JointVec strength{};
  fw::JointVec qd_prev{};

  fw::Sensors sensors{};
  GroundTruth truth{};
  std::mt19937_64 rng;
  std::normal_distribution<float> normal{0.0f, 1.0f};
  double time = 0.0;
  std::uint64_t steps = 0;
  float default_height = 0.0f;

  explicit Impl(const WorldConfig& config);
  ~Impl();
  void build_robot();
  void reset(const ResetOptions& o);
  void physics_step() noexcept;
  void refresh() noexcept;
  float gauss(float std_dev) noexcept { return std_dev > 0.0f ? std_dev * normal(rng) : 0.0f; }
};

World::Impl::Impl(const WorldConfig& config)
    : cfg(config), field(config.mu, config.combine), switches(config.switches), rng(config.seed) {
  detail::install_process_callbacks();
  for (const FrictionPatch& p : cfg.patches) field.add_patch(p);
  std::stable_sort(switches.begin(), switches.end(),
                   [](const FrictionSwitch& a, const FrictionSwitch& b) { return a.t_s < b.t_s; });
  physics_dt = cfg.dt_s / static_cast<float>(cfg.substeps);
  physics_dt_exact = std::round(static_cast<double>(cfg.dt_s) * 1e9) * 1e-9 / cfg.substeps;

  if (cfg.skip_idle_narrow_phase) dispatcher.setNearCallback(&detail::ground_near_callback);
  world.getDispatchInfo().m_useContinuous = false;  // see MultiBodyWorldWithoutPrediction
  world.setGravity(btVector3(0, 0, -cfg.gravity_mps2));
  world.getSolverInfo().m_numIterations = cfg.solver_iterations;

  ground.setCollisionShape(&ground_shape);
  detail::attach_friction_field(ground, field);
  world.addCollisionObject(&ground, kGroupGround, kGroupRobot);

  build_robot();
}

World::Impl::~Impl() {
  for (auto& c : limit_constraints) {
    if (c) world.removeMultiBodyConstraint(c.get());
  }
  for (auto& c : link_colliders) {
    if (c) world.removeCollisionObject(c.get());
  }
  if (base_collider) world.removeCollisionObject(base_collider.get());
  if (body) world.removeMultiBody(body.get());
  world.removeCollisionObject(&ground);
}

void World::Impl::build_robot() {
  const fw::RobotDescription& r = cfg.robot;
  trunk_com = to_bt(r.trunk.com_m);

  body = std::make_unique<btMultiBody>(kLinks, r.trunk.mass_kg, to_bt(r.trunk.inertia_kg_m2),
                                       /*fixedBase=*/false, /*canSleep=*/false);
  body->setLinearDamping(cfg.linear_damping);
  body->setAngularDamping(cfg.angular_damping);
  body->setHasSelfCollision(false);
  body->setUseGyroTerm(true);

  // Calf link = calf + foot as one rigid body: combined mass, COM and (diagonal) inertia by
  // the parallel-axis theorem; the foot is a solid sphere.
  const float m_calf = r.calf.mass_kg;
  const float m_foot = r.foot_mass_kg;
  const float m_lower = m_calf + m_foot;
  const btVector3 calf_com = to_bt(r.calf.com_m);
  const btVector3 foot_pos(0, 0, -r.calf_length_m);
  const btVector3 lower_com = (calf_com * m_calf + foot_pos * m_foot) / m_lower;
  auto parallel = [](float m, const btVector3& d) {
    return btVector3(m * (d.y() * d.y() + d.z() * d.z()), m * (d.x() * d.x() + d.z() * d.z()),
                     m * (d.x() * d.x() + d.y() * d.y()));
  };
  const float foot_self = 0.4f * m_foot * r.foot_radius_m * r.foot_radius_m;
  const btVector3 lower_inertia = to_bt(r.calf.inertia_kg_m2) + parallel(m_calf, calf_com - lower_com) +
                                  btVector3(foot_self, foot_self, foot_self) +
                                  parallel(m_foot, foot_pos - lower_com);

  // Collision shapes, positioned relative to each link's COM frame (Bullet's link frame).
  trunk_box = std::make_unique<btBoxShape>(to_bt(r.trunk_box_m) * 0.5f);
  thigh_capsule = std::make_unique<btCapsuleShapeZ>(cfg.limbs.thigh_radius_m, r.thigh_length_m);
  const float calf_r = cfg.limbs.calf_radius_m;
  const float calf_low = -r.calf_length_m + r.foot_radius_m + kCalfFootGap_m;  // lowest point
  const float calf_height = std::max(0.01f, -(calf_low + calf_r) );  // cap centres 0 .. low + r
  calf_capsule = std::make_unique<btCapsuleShapeZ>(calf_r, calf_height);
  foot_sphere = std::make_unique<btSphereShape>(r.foot_radius_m);

  trunk_shape = std::make_unique<btCompoundShape>(false, 1);
  trunk_shape->addChildShape(btTransform(btQuaternion::getIdentity(), -trunk_com), trunk_box.get());
  base_collider = std::make_unique<btMultiBodyLinkCollider>(body.get(), -1);
  base_collider->setCollisionShape(trunk_shape.get());
  base_collider->setFriction(kFootMaterialMu);
  base_collider->setRestitution(0);
  world.addCollisionObject(base_collider.get(), kGroupRobot, kGroupGround);
  body->setBaseCollider(base_collider.get());

  const btQuaternion identity = btQuaternion::getIdentity();
  for (int leg = 0; leg < fw::kNumLegs; ++leg) {
    const float side = fw::leg_side(leg);
    const float front = fw::leg_front(leg);
    const int hip = fw::joint_index(leg, 0);
    const int thigh = hip + 1;
    const int calf = hip + 2;
    // The description gives the front-left leg; the others mirror it.
    const btVector3 hip_pivot(front * r.hip_offset_x_m, side * r.hip_offset_y_m, 0);
    const btVector3 hip_com(front * r.hip.com_m.x, side * r.hip.com_m.y, r.hip.com_m.z);
    const btVector3 thigh_pivot(0, side * r.thigh_offset_y_m, 0);
    const btVector3 thigh_com(r.thigh.com_m.x, side * r.thigh.com_m.y, r.thigh.com_m.z);
    const btVector3 calf_pivot(0, 0, -r.thigh_length_m);

    body->setupRevolute(hip, r.hip.mass_kg, to_bt(r.hip.inertia_kg_m2), -1, identity,
                        btVector3(1, 0, 0), hip_pivot - trunk_com, hip_com, true);
    body->setupRevolute(thigh, r.thigh.mass_kg, to_bt(r.thigh.inertia_kg_m2), hip, identity,
                        btVector3(0, 1, 0), thigh_pivot - hip_com, thigh_com, true);
    body->setupRevolute(calf, m_lower, lower_inertia, thigh, identity, btVector3(0, 1, 0),
                        calf_pivot - thigh_com, lower_com, true);

    thigh_shapes[static_cast<std::size_t>(leg)] = std::make_unique<btCompoundShape>(false, 1);
    thigh_shapes[static_cast<std::size_t>(leg)]->addChildShape(
        btTransform(identity, btVector3(0, 0, -0.5f * r.thigh_length_m) - thigh_com), thigh_capsule.get());
    calf_shapes[static_cast<std::size_t>(leg)] = std::make_unique<btCompoundShape>(false, 2);
    calf_shapes[static_cast<std::size_t>(leg)]->addChildShape(
        btTransform(identity, btVector3(0, 0, -0.5f * calf_height) - lower_com), calf_capsule.get());
    calf_shapes[static_cast<std::size_t>(leg)]->addChildShape(btTransform(identity, foot_pos - lower_com),
                                                              foot_sphere.get());
    foot_in_calf[static_cast<std::size_t>(leg)] = foot_pos - lower_com;

    auto add_collider = [&](int link, btCollisionShape* shape) {
      auto col = std::make_unique<btMultiBodyLinkCollider>(body.get(), link);
      col->setCollisionShape(shape);
      col->setFriction(kFootMaterialMu);
      col->setRestitution(0);
      world.addCollisionObject(col.get(), kGroupRobot, kGroupGround);
      body->getLink(link).m_collider = col.get();
      link_colliders[static_cast<std::size_t>(link)] = std::move(col);
    };
    add_collider(thigh, thigh_shapes[static_cast<std::size_t>(leg)].get());
    add_collider(calf, calf_shapes[static_cast<std::size_t>(leg)].get());
  }
  body->finalizeMultiDof();
  world.addMultiBody(body.get());

  if (cfg.joint_limits) {
    for (int j = 0; j < kLinks; ++j) {
      const fw::JointLimits& lim = r.limits[static_cast<std::size_t>(j % fw::kJointsPerLeg)];
      // Same limits on every leg, as the description and the firmware use them.
      auto c = std::make_unique<btMultiBodyJointLimitConstraint>(body.get(), j, lim.q_min_rad, lim.q_max_rad);
      world.addMultiBodyConstraint(c.get());
      limit_constraints[static_cast<std::size_t>(j)] = std::move(c);
    }
  }
  scratch_rot.resize(kLinks + 1);
  scratch_pos.resize(kLinks + 1);
}

void World::Impl::reset(const ResetOptions& o) {
  const fw::RobotDescription& r = cfg.robot;
  btQuaternion rot;
  rot.setEulerZYX(o.yaw_rad, o.pitch_rad, o.roll_rad);
  const btMatrix3x3 basis(rot);

  auto place = [&](float z_origin) {
    const btVector3 origin(o.x_m, o.y_m, z_origin);
    body->setBaseWorldTransform(btTransform(rot, origin + basis * trunk_com));
    body->forwardKinematics(scratch_rot, scratch_pos);
    body->updateCollisionObjectWorldTransforms(scratch_rot, scratch_pos);
  };
  for (int j = 0; j < kLinks; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    body->setJointPos(j, r.default_q_rad[ju] + o.q_offset_rad[ju]);
    body->setJointVel(j, o.qd_rad_s[ju]);
  }
  body->setBaseVel(btVector3(o.base_lin_vel_world_mps[0], o.base_lin_vel_world_mps[1], o.base_lin_vel_world_mps[2]));
  body->setBaseOmega(btVector3(o.base_omega_world_rad_s[0], o.base_omega_world_rad_s[1], o.base_omega_world_rad_s[2]));
  place(0.0f);
  float lowest = 1e9f;
  for (int leg = 0; leg < fw::kNumLegs; ++leg) {
    const btTransform& t = body->getLink(fw::joint_index(leg, 2)).m_cachedWorldTransform;
    lowest = std::min(lowest, static_cast<float>((t * foot_in_calf[static_cast<std::size_t>(leg)]).z()) - r.foot_radius_m);
  }
  place(-lowest + o.height_offset_m);
  body->clearForcesAndTorques();
  body->clearConstraintForces();

  // Forget contacts of the previous episode (their warm-start impulses would kick). Clearing
  // the manifolds keeps the collision algorithms, so reset() allocates nothing.
  for (int i = 0; i < dispatcher.getNumManifolds(); ++i) dispatcher.getManifoldByIndexInternal(i)->clearManifold();

  // Motor strengths and the command history.
  std::uniform_real_distribution<float> uni(cfg.randomisation.motor_strength_min, cfg.randomisation.motor_strength_max);
  for (float& s : strength) {
    s = cfg.randomisation.motor_strength_max > cfg.randomisation.motor_strength_min ? uni(rng)
                                                                                     : cfg.randomisation.motor_strength_min;
  }
  current = fw::Actuation{};
  history.fill(fw::Actuation{});
  history_pos = 0;
  command_seen = false;

  field.set_base_mu(o.mu > 0.0f ? o.mu : cfg.mu);
  field.set_mode(cfg.combine);
  next_switch = 0;
  time = 0.0;
  steps = 0;
  truth.tau_nm.fill(0.0f);
  for (int j = 0; j < kLinks; ++j) qd_prev[static_cast<std::size_t>(j)] = static_cast<float>(body->getJointVel(j));
  refresh();
  truth.qdd_rad_s2.fill(0.0f);
}

void World::Impl::physics_step() noexcept {
  while (next_switch < switches.size() && switches[next_switch].t_s <= time + 1e-9) {
    field.set_base_mu(switches[next_switch].mu);
    ++next_switch;
  }
  // Latency: the motor driver acts on the command of `latency` physics steps ago.
  history[static_cast<std::size_t>(history_pos)] = current;
  const int lat = cfg.randomisation.latency_physics_steps;
  const fw::Actuation& a = history[static_cast<std::size_t>((history_pos - lat + kHistory) % kHistory)];
  history_pos = (history_pos + 1) % kHistory;

  const fw::RobotDescription& r = cfg.robot;
  for (int j = 0; j < kLinks; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    const fw::JointLimits& lim = r.limits[ju % fw::kJointsPerLeg];
    const float q = static_cast<float>(body->getJointPos(j));
    const float qd = static_cast<float>(body->getJointVel(j));
    // The PD law and the torque-speed envelope of quadfx/fw/pd.hpp (the supervisor's too).
    const float tau = fw::motor_torque(strength[ju] * fw::pd_torque(a, static_cast<unsigned>(j), q, qd), qd, lim);
    truth.tau_nm[ju] = tau;
    body->addJointTorque(j, tau);
  }
  world.stepSimulation(physics_dt, 0, physics_dt);
  ++steps;
  time = static_cast<double>(steps) * physics_dt_exact;
}

void World::Impl::refresh() noexcept {
  const fw::RobotDescription& r = cfg.robot;
  GroundTruth& gt = truth;
  gt.time_s = time;

  const btTransform base = body->getBaseWorldTransform();
  const btMatrix3x3& rot = base.getBasis();
  const btVector3 origin = base.getOrigin() - rot * trunk_com;
  const btVector3 omega_w = body->getBaseOmega();
  const btVector3 vel_w = body->getBaseVel() + omega_w.cross(origin - base.getOrigin());
  const btQuaternion q = base.getRotation();
  gt.base_pos_world_m = to_vec3(origin);
  gt.base_quat_wxyz = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()),
                       static_cast<float>(q.z())};
  btScalar yaw = 0, pitch = 0, roll = 0;
  rot.getEulerZYX(yaw, pitch, roll);
  gt.rpy_rad = {static_cast<float>(roll), static_cast<float>(pitch), static_cast<float>(yaw)};
  const btMatrix3x3 yaw_rot(btQuaternion(btVector3(0, 0, 1), yaw));
  gt.base_lin_vel_world_mps = to_vec3(vel_w);
  gt.base_lin_vel_yaw_mps = to_vec3(yaw_rot.transpose() * vel_w);
  gt.base_omega_world_rad_s = to_vec3(omega_w);
  gt.base_omega_body_rad_s = to_vec3(rot.transpose() * omega_w);
  gt.base_omega_yaw_rad_s = to_vec3(yaw_rot.transpose() * omega_w);

  // Link velocities (in link frames, of each link's COM). The calf poses are the colliders'
  // world transforms: Bullet's step ends by setting them from the integrated state
  // (updateCollisionObjectWorldTransforms), the same pose btMultiBody::forwardKinematics
  // would compute again; reset() sets them the same way.
  body->compTreeLinkVelocities(link_omega.data(), link_vel.data());

  for (int leg = 0; leg < fw::kNumLegs; ++leg) {
    const auto lu = static_cast<std::size_t>(leg);
    const int calf = fw::joint_index(leg, 2);
    const btTransform& t = link_colliders[static_cast<std::size_t>(calf)]->getWorldTransform();
    const btVector3 centre = t * foot_in_calf[lu];
    const btVector3 w = t.getBasis() * link_omega[static_cast<std::size_t>(calf + 1)];
    const btVector3 v_com = t.getBasis() * link_vel[static_cast<std::size_t>(calf + 1)];
    const btVector3 v_centre = v_com + w.cross(centre - t.getOrigin());
    const btVector3 v_contact = v_centre + w.cross(btVector3(0, 0, -r.foot_radius_m));
    FootTruth& f = gt.feet[lu];
    f.pos_world_m = to_vec3(centre);
    f.contact_vel_world_mps = to_vec3(v_contact);
    f.normal_force_n = 0.0f;
    f.friction_force_world_n = {0.0f, 0.0f, 0.0f};
    f.effective_mu = field.effective_mu_at(static_cast<float>(centre.x()));
    gt.thigh_collision[lu] = false;
    gt.calf_collision[lu] = false;
  }
  gt.trunk_collision = false;
  gt.contact_points = 0;

  // Contacts with the ground, classified by link (and, on the calf link, foot vs shin).
  const int num_manifolds = dispatcher.getNumManifolds();
  for (int i = 0; i < num_manifolds; ++i) {
    const btPersistentManifold* m = dispatcher.getManifoldByIndexInternal(i);
    const bool ground0 = m->getBody0() == &ground;
    if (!ground0 && m->getBody1() != &ground) continue;
    const btMultiBodyLinkCollider* col = btMultiBodyLinkCollider::upcast(ground0 ? m->getBody1() : m->getBody0());
    if (col == nullptr || col->m_multiBody != body.get()) continue;
    const int link = col->m_link;
    gt.contact_points += m->getNumContacts();
    for (int p = 0; p < m->getNumContacts(); ++p) {
      const btManifoldPoint& cp = m->getContactPoint(p);
      if (cp.getDistance() > 0 && cp.m_appliedImpulse <= 0) continue;  // not touching
      const float fn = static_cast<float>(cp.m_appliedImpulse) / physics_dt;
      if (link < 0) {
        gt.trunk_collision = true;
        continue;
      }
      const int leg = link / fw::kJointsPerLeg;
      const int part = link % fw::kJointsPerLeg;
      const auto lu = static_cast<std::size_t>(leg);
      if (part == 1) {
        gt.thigh_collision[lu] = true;
      } else if (part == 2) {
        const btVector3& local = ground0 ? cp.m_localPointB : cp.m_localPointA;
        if ((local - foot_in_calf[lu]).length() <= r.foot_radius_m + kFootContactTolerance_m) {
          // Friction impulses act on body A along the friction directions; flip for B.
          const btVector3 ff = (cp.m_lateralFrictionDir1 * cp.m_appliedImpulseLateral1 +
                                cp.m_lateralFrictionDir2 * cp.m_appliedImpulseLateral2) /
                               physics_dt * (ground0 ? -1.0f : 1.0f);
          FootTruth& f = gt.feet[lu];
          f.normal_force_n += fn;
          f.friction_force_world_n[0] += static_cast<float>(ff.x());
          f.friction_force_world_n[1] += static_cast<float>(ff.y());
          f.friction_force_world_n[2] += static_cast<float>(ff.z());
        } else {
          gt.calf_collision[lu] = true;
        }
      }
    }
  }
  gt.num_collisions = gt.trunk_collision ? 1 : 0;
  for (int leg = 0; leg < fw::kNumLegs; ++leg) {
    const auto lu = static_cast<std::size_t>(leg);
    gt.feet[lu].in_contact = gt.feet[lu].normal_force_n > 0.0f;
    gt.num_collisions += (gt.thigh_collision[lu] ? 1 : 0) + (gt.calf_collision[lu] ? 1 : 0);
  }

  for (int j = 0; j < kLinks; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    gt.q_rad[ju] = static_cast<float>(body->getJointPos(j));
    gt.qd_rad_s[ju] = static_cast<float>(body->getJointVel(j));
    gt.qdd_rad_s2[ju] = (gt.qd_rad_s[ju] - qd_prev[ju]) / cfg.dt_s;
    qd_prev[ju] = gt.qd_rad_s[ju];
  }
  gt.motor_strength = strength;
  gt.effective_mu_under_base = field.effective_mu_at(gt.base_pos_world_m[0]);
  gt.fallen = gt.base_pos_world_m[2] < cfg.fall_height_m || std::fabs(gt.rpy_rad[0]) > cfg.fall_angle_rad ||
              std::fabs(gt.rpy_rad[1]) > cfg.fall_angle_rad;

  // What the board sees.
  const Randomisation& n = cfg.randomisation;
  const btVector3 g_body = rot.transpose() * btVector3(0, 0, -1);
  for (int k = 0; k < 3; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    sensors.projected_gravity[ku] = static_cast<float>(g_body[k]) + gauss(n.gravity_noise);
    sensors.omega_body_rad_s[ku] = gt.base_omega_body_rad_s[ku] + gauss(n.gyro_noise_rad_s);
  }
  for (std::size_t j = 0; j < static_cast<std::size_t>(kLinks); ++j) {
    sensors.q_rad[j] = gt.q_rad[j] + gauss(n.joint_pos_noise_rad);
    sensors.qd_rad_s[j] = gt.qd_rad_s[j] + gauss(n.joint_vel_noise_rad_s);
  }
}

World::World(const WorldConfig& config) {
  const std::string problem = validate(config);
  if (!problem.empty()) throw std::invalid_argument("quadfx::sim::World: " + problem);
  impl_ = std::make_unique<Impl>(config);
  impl_->reset(ResetOptions{});
  impl_->default_height = impl_->truth.base_pos_world_m[2];
}

World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

void World::reset(const ResetOptions& options) { impl_->reset(options); }

void World::apply(const fw::Actuation& actuation) noexcept {
  impl_->current = actuation;
  if (!impl_->command_seen) {
    impl_->history.fill(actuation);  // no limp start while the latency line fills
    impl_->command_seen = true;
  }
}

void World::step() noexcept {
  for (int s = 0; s < impl_->cfg.substeps; ++s) impl_->physics_step();
  impl_->refresh();
}

const fw::Sensors& World::sensors() const noexcept { return impl_->sensors; }
const GroundTruth& World::truth() const noexcept { return impl_->truth; }

void World::set_mu(float mu) noexcept {
  if (mu > 0.0f) impl_->field.set_base_mu(mu);
}
void World::set_combine(CombineMode mode) noexcept { impl_->field.set_mode(mode); }
const FrictionField& World::friction() const noexcept { return impl_->field; }
const WorldConfig& World::config() const noexcept { return impl_->cfg; }
double World::time_s() const noexcept { return impl_->time; }
std::uint64_t World::physics_steps() const noexcept { return impl_->steps; }
float World::default_pose_height_m() const noexcept { return impl_->default_height; }

}  // namespace quadfx::sim
