#include "quadfx/fw/robot.hpp"

namespace quadfx::fw {

// Go1 figures from the public walk-these-ways go1.urdf (masses, lengths, limits); inertias
// are that file's diagonal terms rounded to three significant figures.
const RobotDescription kGo1 = {
    /*trunk=*/{4.8f, {0.0112f, 0.0045f, -0.0003f}, {0.0158f, 0.0378f, 0.0457f}},
    /*trunk_box_m=*/{0.3762f, 0.0935f, 0.114f},
    /*hip=*/{0.510f, {-0.0054f, 0.0019f, 0.0f}, {0.000312f, 0.000411f, 0.000261f}},
    /*thigh=*/{0.899f, {-0.0035f, -0.0033f, -0.0272f}, {0.00529f, 0.00520f, 0.00107f}},
    /*calf=*/{0.158f, {0.0047f, 0.0f, -0.1140f}, {0.00183f, 0.00184f, 0.0000338f}},
    /*foot_mass_kg=*/0.06f,
    /*foot_radius_m=*/0.02f,
    /*hip_offset_x_m=*/0.1881f,
    /*hip_offset_y_m=*/0.04675f,
    /*thigh_offset_y_m=*/0.08f,
    /*thigh_length_m=*/0.213f,
    /*calf_length_m=*/0.213f,
    /*limits=*/{{
        {-0.803f, 0.803f, 23.7f, 30.1f},   // hip
        {-1.047f, 4.189f, 23.7f, 30.1f},   // thigh
        {-2.697f, -0.916f, 33.5f, 20.1f},  // calf
    }},
    /*default_q_rad=*/{{
        0.1f, 0.8f, -1.5f,    // FL
        -0.1f, 0.8f, -1.5f,   // FR
        0.1f, 1.0f, -1.5f,    // RL
        -0.1f, 1.0f, -1.5f,   // RR
    }},
    /*nominal_base_height_m=*/0.30f,
};

float total_mass_kg(const RobotDescription& r) noexcept {
  return r.trunk.mass_kg +
         static_cast<float>(kNumLegs) *
             (r.hip.mass_kg + r.thigh.mass_kg + r.calf.mass_kg + r.foot_mass_kg);
}

}  // namespace quadfx::fw
