// The controller the board firmware runs, and the same type for the host's shadow loop in
// host-in-the-loop (so the two can be compared bit for bit given the same frames).
//
// In order of preference:
//   1. quadfx/fw/deployed_models.hpp (the shipped networks): DeployedAdaptiveController;
//   2. the generated example networks (weights/generated/example_policy.hpp, ...) in the
//      AdaptiveController with the generated decision table;
//   3. the reference gait alone.
// board_network_trace() fills the telemetry's network trace (policy output, CRC-32 of the
// network inputs) for the adaptive controllers.
#pragma once

#include <cstdint>

#include "quadfx/link/crc32.hpp"
#include "quadfx/link/protocol.hpp"

#if __has_include("quadfx/fw/deployed_models.hpp")
#include "quadfx/fw/deployed_models.hpp"
#define QUADFX_BOARD_ADAPTIVE 1
namespace quadfx::app {
using BoardController = fw::DeployedAdaptiveController;
inline constexpr const char* kBoardControllerName = "adaptive (shipped networks)";
}  // namespace quadfx::app
#elif __has_include("example_policy.hpp") && __has_include("example_estimator.hpp") && \
    __has_include("decision_table.hpp")
#include "decision_table.hpp"
#include "example_estimator.hpp"
#include "example_policy.hpp"
#include "quadfx/fw/adaptive_controller.hpp"
#define QUADFX_BOARD_ADAPTIVE 1
namespace quadfx::app {
struct ExampleDecisionTable {
  static float lookup(float mu, float speed_mps) noexcept {
    return weights::decision_table::com_height_offset_m(mu, speed_mps);
  }
};
using BoardController = fw::AdaptiveController<weights::example_policy::Model,
                                               weights::example_estimator::Model, ExampleDecisionTable>;
inline constexpr const char* kBoardControllerName = "adaptive (generated example networks)";
}  // namespace quadfx::app
#else
#include "quadfx/fw/reference_controller.hpp"
#define QUADFX_BOARD_ADAPTIVE 0
namespace quadfx::app {
using BoardController = fw::ReferenceController;
inline constexpr const char* kBoardControllerName = "reference gait";
}  // namespace quadfx::app
#endif

namespace quadfx::app {

/// NetworkTraceFn for BoardController (ctx: the BoardController).
inline void board_network_trace(void* ctx, link::NetworkTrace& trace) noexcept {
#if QUADFX_BOARD_ADAPTIVE
  const auto& c = *static_cast<const BoardController*>(ctx);
  trace.action = c.core().last_action();
  trace.observation_crc = link::crc32(reinterpret_cast<const std::uint8_t*>(c.observation()),
                                      sizeof(float) * fw::kPolicyObsSize);
  trace.estimator_input_crc = link::crc32(reinterpret_cast<const std::uint8_t*>(c.estimator_input()),
                                          sizeof(float) * fw::kEstimatorInputSize);
#else
  (void)ctx;
  trace = link::NetworkTrace{};
#endif
}

}  // namespace quadfx::app
