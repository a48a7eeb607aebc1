#include "quadfx/train/mirror.hpp"

namespace quadfx::train {

namespace {

constexpr int kMirrorLeg[fw::kNumLegs] = {1, 0, 3, 2};  // FL FR RL RR -> FR FL RR RL

/// Joint block of 12 (leg-major: hip, thigh, calf) at `offset`: legs exchanged, hip negated.
template <int N>
void mirror_joints(SignedPermutation<N>& m, int offset) {
  for (int leg = 0; leg < fw::kNumLegs; ++leg) {
    for (int k = 0; k < fw::kJointsPerLeg; ++k) {
      const auto i = static_cast<std::size_t>(offset + leg * fw::kJointsPerLeg + k);
      m.source[i] = offset + kMirrorLeg[leg] * fw::kJointsPerLeg + k;
      m.sign[i] = k == 0 ? -1.0f : 1.0f;
    }
  }
}

/// Per-leg block of 4 at `offset`: legs exchanged.
template <int N>
void mirror_legs(SignedPermutation<N>& m, int offset) {
  for (int leg = 0; leg < fw::kNumLegs; ++leg) {
    const auto i = static_cast<std::size_t>(offset + leg);
    m.source[i] = offset + kMirrorLeg[leg];
    m.sign[i] = 1.0f;
  }
}

SignedPermutation<fw::kPolicyObsSize> make_observation_mirror() {
  using L = fw::PolicyObsLayout;
  SignedPermutation<fw::kPolicyObsSize> m;
  for (int i = 0; i < fw::kPolicyObsSize; ++i) {  // identity first: scalars keep their value
    m.source[static_cast<std::size_t>(i)] = i;
    m.sign[static_cast<std::size_t>(i)] = 1.0f;
  }
  m.sign[L::kGravity + 1] = -1.0f;     // vector: y
  m.sign[L::kOmega + 0] = -1.0f;       // pseudovector: x and z
  m.sign[L::kOmega + 2] = -1.0f;
  m.sign[L::kCommandVel + 1] = -1.0f;  // vy
  m.sign[L::kCommandVel + 2] = -1.0f;  // wz
  mirror_joints(m, L::kJointPos);
  mirror_joints(m, L::kJointVel);
  mirror_joints(m, L::kLastAction);
  mirror_legs(m, L::kPhaseSin);
  mirror_legs(m, L::kDesiredContact);
  return m;
}

SignedPermutation<fw::kActionSize> make_action_mirror() {
  SignedPermutation<fw::kActionSize> m;
  mirror_joints(m, 0);
  return m;
}

}  // namespace

const SignedPermutation<fw::kPolicyObsSize>& mirror_observation() {
  static const auto m = make_observation_mirror();
  return m;
}

const SignedPermutation<fw::kActionSize>& mirror_action() {
  static const auto m = make_action_mirror();
  return m;
}

}  // namespace quadfx::train
