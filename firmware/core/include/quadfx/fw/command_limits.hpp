// The operator command ranges: one constexpr table for everything that checks or clamps a
// fw::Commands (the board's supervisor, the simulator's option validation, the reference
// controller's own sanitising). The paper's Table 2 (vx, vy, wz, gait frequency, CoM height
// offset, swing height) plus duty and pitch, which the table does not list.
#pragma once

#include "quadfx/fw/types.hpp"

namespace quadfx::fw {

struct CommandRange {
  float min;
  float max;
  /// False for NaN.
  constexpr bool contains(float x) const noexcept { return x >= min && x <= max; }
  /// NaN stays NaN (callers replace non-finite values first).
  constexpr float clamp(float x) const noexcept { return x < min ? min : (x > max ? max : x); }
};

struct CommandTable {
  CommandRange vx_mps;
  CommandRange vy_mps;
  CommandRange wz_rad_s;
  CommandRange freq_hz;
  CommandRange duty;
  CommandRange com_height_offset_m;
  CommandRange swing_height_m;
  CommandRange pitch_rad;
};

inline constexpr CommandTable kCommandLimits = {
    /*vx_mps=*/{-3.0f, 3.0f},
    /*vy_mps=*/{-1.0f, 1.0f},
    /*wz_rad_s=*/{-1.0f, 1.0f},
    /*freq_hz=*/{1.5f, 4.0f},
    /*duty=*/{0.2f, 0.8f},
    /*com_height_offset_m=*/{-0.45f, 0.10f},
    /*swing_height_m=*/{0.03f, 0.30f},
    /*pitch_rad=*/{-0.4f, 0.4f},
};

// The defaults of fw::Commands are inside the table (a NaN command is replaced by them).
static_assert(kCommandLimits.vx_mps.contains(Commands{}.vx_mps), "default vx outside the table");
static_assert(kCommandLimits.freq_hz.contains(Commands{}.freq_hz), "default frequency outside the table");
static_assert(kCommandLimits.duty.contains(Commands{}.duty), "default duty outside the table");
static_assert(kCommandLimits.com_height_offset_m.contains(Commands{}.com_height_offset_m), "default CoM offset");
static_assert(kCommandLimits.swing_height_m.contains(Commands{}.swing_height_m), "default swing height");
static_assert(kCommandLimits.pitch_rad.contains(Commands{}.pitch_rad), "default pitch outside the table");

}  // namespace quadfx::fw
