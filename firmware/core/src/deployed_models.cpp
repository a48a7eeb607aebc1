// Compiles the deployed controllers once in the core library (host and board), so a size or
// interface mismatch between the generated networks and the firmware is a build error here.
#include "quadfx/fw/deployed_models.hpp"

namespace quadfx::fw {

#if QUADFX_DEPLOYED_AVAILABLE
template class PolicyController<DeployedPolicy>;
template class AdaptiveController<DeployedPolicy, DeployedEstimator, GeneratedDecisionTable>;
#endif

}  // namespace quadfx::fw
