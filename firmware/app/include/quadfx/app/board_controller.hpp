// The controllers the board firmware can run, shared with the host's shadow loop in
// host-in-the-loop (so the two can be compared bit for bit given the same frames).
//
//   AdaptiveBoardController: fw::DeployedAdaptiveController (quadfx/fw/deployed_models.hpp:
//     the trained networks; the seeded examples stand in for the host tests only: quadfx-fw
//     does not build without the trained ones), when networks exist.
//   ReferenceBoardController: the reference gait alone (no network).
//
// The firmware ELF quadfx-fw runs the adaptive controller (the reference one without
// networks); quadfx-fw-reference (QUADFX_FW_REFERENCE) always runs the reference gait.
// network_trace<C>() fills the telemetry's network trace (policy output, CRC-32 of the
// network input vectors) for a controller of type C.
#pragma once

#include <cstdint>
#include <type_traits>

#include "quadfx/fw/reference_controller.hpp"
#include "quadfx/link/crc32.hpp"
#include "quadfx/link/protocol.hpp"

#include "quadfx/fw/deployed_models.hpp"

#include "quadfx/app/self_test.hpp"

#if QUADFX_DEPLOYED_AVAILABLE && QUADFX_DEPLOYED_TRAINED
#include "estimator.golden.hpp"
#include "policy.golden.hpp"
#elif QUADFX_DEPLOYED_AVAILABLE
#include "example_estimator.golden.hpp"
#include "example_policy.golden.hpp"
#endif

#if QUADFX_DEPLOYED_AVAILABLE && QUADFX_DEPLOYED_HAVE_TABLE
#define QUADFX_HAVE_ADAPTIVE 1
namespace quadfx::app {
using AdaptiveBoardController = fw::DeployedAdaptiveController;
inline constexpr const char* kAdaptiveControllerName =
    QUADFX_DEPLOYED_TRAINED ? "adaptive (trained networks)" : "adaptive (seeded example networks)";
}  // namespace quadfx::app
#else
#define QUADFX_HAVE_ADAPTIVE 0
#endif

namespace quadfx::app {

using ReferenceBoardController = fw::ReferenceController;
inline constexpr const char* kReferenceControllerName = "reference gait";

#if QUADFX_HAVE_ADAPTIVE && !defined(QUADFX_FW_REFERENCE)
using BoardController = AdaptiveBoardController;
inline constexpr const char* kBoardControllerName = kAdaptiveControllerName;
#else
using BoardController = ReferenceBoardController;
inline constexpr const char* kBoardControllerName = kReferenceControllerName;
#endif

/// The boot self-test of the board's networks (self_test.hpp); all zero without networks.
inline SelfTestResult board_self_test() noexcept {
  SelfTestResult r;
#if QUADFX_HAVE_ADAPTIVE && !defined(QUADFX_FW_REFERENCE)
#if QUADFX_DEPLOYED_TRAINED
  namespace pg = ::quadfx::weights::policy::golden;
  namespace eg = ::quadfx::weights::estimator::golden;
#else
  namespace pg = ::quadfx::weights::example_policy::golden;
  namespace eg = ::quadfx::weights::example_estimator::golden;
#endif
  r.policy_steps = pg::kSteps;
  r.policy_mismatches = golden_mismatches<fw::DeployedPolicy>(pg::kRawInput, pg::kInputQ, pg::kOutputQ);
  r.estimator_steps = eg::kSteps;
  r.estimator_mismatches =
      golden_mismatches_recurrent<fw::DeployedEstimator>(eg::kRawInput, eg::kInputQ, eg::kOutputQ);
#endif
  return r;
}

/// NetworkTraceFn for a controller of type C (ctx: the controller).
template <class C>
void network_trace(void* ctx, link::NetworkTrace& trace) noexcept {
  if constexpr (std::is_same_v<C, ReferenceBoardController>) {
    (void)ctx;
    trace = link::NetworkTrace{};
  } else {
    const auto& c = *static_cast<const C*>(ctx);
    trace.action = c.core().last_action();
    trace.observation_crc = link::crc32(reinterpret_cast<const std::uint8_t*>(c.observation()),
                                        sizeof(float) * fw::kPolicyObsSize);
    trace.estimator_input_crc = link::crc32(reinterpret_cast<const std::uint8_t*>(c.estimator_input()),
                                            sizeof(float) * fw::kEstimatorInputSize);
  }
}

}  // namespace quadfx::app
