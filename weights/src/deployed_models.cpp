// Compiles the shipped controllers once in quadfx_weights (host and board), so a size or
// interface mismatch between the generated networks and the firmware core is a build error here.
#include "quadfx/fw/deployed_models.hpp"

namespace quadfx::fw {

template class PolicyController<DeployedPolicy>;
template class AdaptiveController<DeployedPolicy, DeployedEstimator, GeneratedDecisionTable>;

}  // namespace quadfx::fw
