// Robot description: the single source of every physical number of the robot.
//
// The simulator builds its btMultiBody from this struct and the firmware's kinematics,
// controllers and safety limits read it; no other file may hard-code a mass, a length or a
// limit. Figures are the public Go1 ones (walk-these-ways go1.urdf).
//
// Frames: base frame x forward, y left, z up. Legs in the order FL, FR, RL, RR; joints per
// leg in the order hip (abduction, about +x), thigh (about +y), calf (about +y). With all
// joint angles zero a leg hangs straight down; a positive thigh angle swings the foot
// backwards (rotation about +y), the calf angle is relative to the thigh and negative
// (knee bent backwards).
#pragma once

#include <array>
#include <cstdint>

namespace quadfx::fw {

inline constexpr int kNumLegs = 4;
inline constexpr int kJointsPerLeg = 3;
inline constexpr int kNumJoints = kNumLegs * kJointsPerLeg;

enum class Leg : std::uint8_t { FL = 0, FR = 1, RL = 2, RR = 3 };
enum class Joint : std::uint8_t { Hip = 0, Thigh = 1, Calf = 2 };

constexpr int joint_index(int leg, int joint) noexcept { return leg * kJointsPerLeg + joint; }
/// +1 for left legs (FL, RL), -1 for right legs (FR, RR).
constexpr float leg_side(int leg) noexcept { return (leg == 0 || leg == 2) ? 1.0f : -1.0f; }
/// +1 for front legs (FL, FR), -1 for rear legs (RL, RR).
constexpr float leg_front(int leg) noexcept { return leg < 2 ? 1.0f : -1.0f; }

struct Vec3f {
  float x, y, z;
};

/// A rigid link: mass, centre of mass in its own joint frame, principal inertia diagonal.
struct LinkDescription {
  float mass_kg;
  Vec3f com_m;
  Vec3f inertia_kg_m2;
};

struct JointLimits {
  float q_min_rad;
  float q_max_rad;
  float tau_max_nm;
  float qd_max_rad_s;
};

struct RobotDescription {
  LinkDescription trunk;
  Vec3f trunk_box_m;  // collision box, full extents
  LinkDescription hip;
  LinkDescription thigh;
  LinkDescription calf;  // without the foot
  float foot_mass_kg;
  float foot_radius_m;

  float hip_offset_x_m;     // |x| of the hip joints from the trunk origin
  float hip_offset_y_m;     // |y| of the hip joints from the trunk origin
  float thigh_offset_y_m;   // |y| of the thigh joint from the hip joint (outwards)
  float thigh_length_m;
  float calf_length_m;

  std::array<JointLimits, kJointsPerLeg> limits;  // hip, thigh, calf (same for every leg)
  std::array<float, kNumJoints> default_q_rad;    // default standing pose

  /// Nominal trunk height above flat ground in the default pose, m.
  float nominal_base_height_m;
};

/// The Go1-class robot simulated and controlled by quadfx.
extern const RobotDescription kGo1;

/// Total mass of the robot, kg.
float total_mass_kg(const RobotDescription& robot) noexcept;

}  // namespace quadfx::fw
