// The networks the firmware runs: one place to change when trained weights land.
//
// The generated models live in weights/generated/ (quadfx-codegen output, on the include path
// through quadfx::weights). The trained ones are named `policy` and `estimator`; until they
// exist the seeded examples (`example_policy`, `example_estimator`) stand in, so the whole
// pipeline builds and runs. QUADFX_DEPLOYED_TRAINED says which it is (1 = trained).
#pragma once

#if __has_include("policy.hpp") && __has_include("estimator.hpp")
#include "estimator.hpp"
#include "policy.hpp"
#define QUADFX_DEPLOYED_TRAINED 1
#define QUADFX_DEPLOYED_AVAILABLE 1
#elif __has_include("example_policy.hpp") && __has_include("example_estimator.hpp")
#include "example_estimator.hpp"
#include "example_policy.hpp"
#define QUADFX_DEPLOYED_TRAINED 0
#define QUADFX_DEPLOYED_AVAILABLE 1
#else
#define QUADFX_DEPLOYED_TRAINED 0
#define QUADFX_DEPLOYED_AVAILABLE 0
#endif

#if __has_include("decision_table.hpp")
#include "decision_table.hpp"
#define QUADFX_DEPLOYED_HAVE_TABLE 1
#else
#define QUADFX_DEPLOYED_HAVE_TABLE 0
#endif

#include "quadfx/fw/adaptive_controller.hpp"
#include "quadfx/fw/policy_controller.hpp"

namespace quadfx::fw {

/// The generated decision table (codegen's weights/generated/decision_table.hpp) as the
/// AdaptiveController's Table; without it, a fixed 0 offset.
struct GeneratedDecisionTable {
  static float lookup(float mu, float speed_mps) noexcept {
#if QUADFX_DEPLOYED_HAVE_TABLE
    return ::quadfx::weights::decision_table::com_height_offset_m(mu, speed_mps);
#else
    (void)mu;
    (void)speed_mps;
    return 0.0f;
#endif
  }
};

#if QUADFX_DEPLOYED_AVAILABLE
#if QUADFX_DEPLOYED_TRAINED
using DeployedPolicy = ::quadfx::weights::policy::Model;
using DeployedEstimator = ::quadfx::weights::estimator::Model;
#else
using DeployedPolicy = ::quadfx::weights::example_policy::Model;
using DeployedEstimator = ::quadfx::weights::example_estimator::Model;
#endif

using DeployedPolicyController = PolicyController<DeployedPolicy>;
using DeployedAdaptiveController =
    AdaptiveController<DeployedPolicy, DeployedEstimator, GeneratedDecisionTable>;
#endif

}  // namespace quadfx::fw
