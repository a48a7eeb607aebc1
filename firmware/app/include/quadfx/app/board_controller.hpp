// The controllers the board firmware can run, shared with the host's shadow loop in
// host-in-the-loop (so the two can be compared bit for bit given the same frames).
//
//   AdaptiveBoardController: fw::DeployedAdaptiveController, the shipped trained networks
//     (quadfx/fw/deployed_models.hpp: this header needs the quadfx::weights target).
//   ReferenceBoardController: the reference gait alone (no network).
//
// The firmware ELF quadfx-fw runs the adaptive controller; quadfx-fw-reference
// (QUADFX_FW_REFERENCE) runs the reference gait. network_trace<C>() fills the telemetry's
// network trace (policy output, CRC-32 of the network input vectors) for a controller of type C.
// A firmware with networks of its own uses the loop without this header (see examples/).
#pragma once

#include <cstdint>
#include <type_traits>

#include "quadfx/fw/reference_controller.hpp"
#include "quadfx/link/crc32.hpp"
#include "quadfx/link/protocol.hpp"

#include "quadfx/fw/deployed_models.hpp"
#include "quadfx/weights/estimator.golden.hpp"
#include "quadfx/weights/policy.golden.hpp"

#include "quadfx/app/self_test.hpp"

namespace quadfx::app {

using AdaptiveBoardController = fw::DeployedAdaptiveController;
inline constexpr const char* kAdaptiveControllerName = "adaptive (trained networks)";
using ReferenceBoardController = fw::ReferenceController;
inline constexpr const char* kReferenceControllerName = "reference gait";

#if !defined(QUADFX_FW_REFERENCE)
using BoardController = AdaptiveBoardController;
inline constexpr const char* kBoardControllerName = kAdaptiveControllerName;
#else
using BoardController = ReferenceBoardController;
inline constexpr const char* kBoardControllerName = kReferenceControllerName;
#endif

/// The boot self-test of the board's networks (self_test.hpp); all zero for the reference gait.
inline SelfTestResult board_self_test() noexcept {
  SelfTestResult r;
#if !defined(QUADFX_FW_REFERENCE)
  namespace pg = ::quadfx::weights::policy::golden;
  namespace eg = ::quadfx::weights::estimator::golden;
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
