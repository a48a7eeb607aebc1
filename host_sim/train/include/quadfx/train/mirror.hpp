// Left-right mirror of the policy's observation and action (the sagittal plane, y -> -y).
//
// The robot and its four gaits are mirror-symmetric, so a policy should answer the mirrored
// observation with the mirrored action. Mirroring a quantity:
//   vectors (projected gravity, commanded velocity):          (x, y, z) -> ( x, -y,  z)
//   pseudovectors (angular velocity, commanded yaw rate):     (x, y, z) -> (-x,  y, -z)
//   per leg: left and right exchange (FL <-> FR, RL <-> RR); the hip (ab/adduction) joint's
//            angle, velocity and action change sign, thigh and calf keep theirs. kGo1's
//            default pose is mirror-symmetric (hip +-0.1 rad), so q - q_default mirrors the same.
//   per-leg phase and desired contact: exchanged with the leg. A gait's mirror is the same gait
//            half a cycle on (trot, pace) or itself (bound, pronk), so the mirrored observation
//            is one the policy also meets.
//   gait frequency, duty, CoM and swing height, pitch command: unchanged.
// Each map is a signed permutation: out[i] = sign[i] * in[source[i]]; applying it twice gives
// the input back.
#pragma once

#include <array>

#include "quadfx/fw/observation.hpp"

namespace quadfx::train {

template <int N>
struct SignedPermutation {
  std::array<int, N> source{};
  std::array<float, N> sign{};
  void apply(const float* in, float* out) const noexcept {
    for (int i = 0; i < N; ++i) out[i] = sign[static_cast<std::size_t>(i)] * in[source[static_cast<std::size_t>(i)]];
  }
};

/// The mirror of the 58-value policy observation (observation.hpp layout).
const SignedPermutation<fw::kPolicyObsSize>& mirror_observation();
/// The mirror of the 12 joint-space actions (FL FR RL RR x hip thigh calf).
const SignedPermutation<fw::kActionSize>& mirror_action();

}  // namespace quadfx::train
