// The networks shipped with quadfx, as the firmware controllers' types: part of the optional
// quadfx::weights target (weights/CMakeLists.txt), never of the portable core.
//
// The generated models are quadfx-codegen's output in weights/generated/quadfx/weights/
// (namespaces quadfx::weights::policy, ::estimator, ::decision_table). A firmware with
// networks of its own does not link quadfx::weights and names its own types instead:
//   fw::AdaptiveController<my::policy::Model, my::estimator::Model, MyTable>
// (see examples/ and firmware/app/README.md).
#pragma once

#include "quadfx/weights/decision_table.hpp"
#include "quadfx/weights/estimator.hpp"
#include "quadfx/weights/policy.hpp"

#include "quadfx/fw/adaptive_controller.hpp"
#include "quadfx/fw/policy_controller.hpp"

namespace quadfx::fw {

/// The shipped decision table (weights/generated/quadfx/weights/decision_table.hpp) as the
/// AdaptiveController's Table.
struct GeneratedDecisionTable {
  static float lookup(float mu, float speed_mps) noexcept {
    return ::quadfx::weights::decision_table::com_height_offset_m(mu, speed_mps);
  }
};

using DeployedPolicy = ::quadfx::weights::policy::Model;
using DeployedEstimator = ::quadfx::weights::estimator::Model;

using DeployedPolicyController = PolicyController<DeployedPolicy>;
using DeployedAdaptiveController =
    AdaptiveController<DeployedPolicy, DeployedEstimator, GeneratedDecisionTable>;

}  // namespace quadfx::fw
