// quadfx-fw: the board firmware. The control loop (firmware/app) on UART0 of the MPS2 board.
//
// Lock-step host-in-the-loop: the simulator sends Sensor + Sync frames, the board answers each
// Sync with an Actuation and a Telemetry frame (protocol.hpp). A Sync with kSyncFlagStop
// ends the session: the board prints its counters and stack high-water mark through
// semihosting and exits with status 0.
//
// Stack: painted with a pattern at start; the high-water mark is the deepest word changed.
#include <cstddef>
#include <cstdint>

#include "quadfx/app/board_controller.hpp"
#include "quadfx/app/control_loop.hpp"
#include "quadfx/drivers/cmsdk_uart.hpp"
#include "quadfx/fw/robot.hpp"
#include "quadfx/hal/board.hpp"

namespace {

namespace app = quadfx::app;
namespace fw = quadfx::fw;
namespace hal = quadfx::hal;
namespace ql = quadfx::link;
using quadfx::drivers::CmsdkUart;

constexpr std::uint32_t kBaud = 1562500u;  // BAUDDIV 16 at 25 MHz (QEMU does not time bytes)

CmsdkUart g_uart0(quadfx::drivers::kMps2Uart0Base);
app::BoardController g_controller;
app::ControlLoop g_loop(g_controller, fw::kGo1,
                        [](void*, const std::uint8_t* d, std::size_t n) { g_uart0.write(d, n); },
                        nullptr);

/// The 24-bit board counter extended to 32 bits (called far more often than once a wrap).
std::uint32_t counter32() {
  static std::uint32_t last = 0, high = 0;
  const std::uint32_t now = hal::counter_now();
  if (now < last) high += 0x01000000u;
  last = now;
  return high | now;
}

}  // namespace

// Every external interrupt lands here (boards/common/startup.cpp); only UART0 RX is enabled.
extern "C" void quadfx_irq_handler() { g_uart0.on_rx_irq(); }

int main() {
  hal::stack_paint();
  g_uart0.init(quadfx::drivers::kMps2PclkHz, kBaud);
  g_loop.set_counter(&counter32);
  g_loop.set_network_trace(&app::network_trace<app::BoardController>, &g_controller);
  hal::log_printf("quadfx-fw: board %s, controller %s, link protocol v%u, UART0 lock-step\n",
                  hal::board_name(), app::kBoardControllerName,
                  static_cast<unsigned>(ql::kProtocolVersion));
  // Boot self-test: the networks against their golden vectors; no Run on a mismatch.
  const app::SelfTestResult st = app::board_self_test();
  g_loop.refuse_run(st.failures());
  hal::log_printf("quadfx-fw: self-test policy %lu/%lu, estimator %lu/%lu golden steps match%s\n",
                  static_cast<unsigned long>(st.policy_steps - st.policy_mismatches),
                  static_cast<unsigned long>(st.policy_steps),
                  static_cast<unsigned long>(st.estimator_steps - st.estimator_mismatches),
                  static_cast<unsigned long>(st.estimator_steps),
                  st.failures() ? ": MISMATCH, Run refused (damping output)" : "");
  g_uart0.enable_rx_irq(quadfx::drivers::kMps2Uart0RxIrq);
  std::uint8_t rx[256];
  while (!g_loop.stop_requested()) {
    g_uart0.wait_for_delimiter();
    const std::size_t n = g_uart0.ring_read(rx, sizeof rx);
    if (n != 0) g_loop.receive(rx, n);
  }
  hal::log_printf("quadfx-fw: stop after %lu periods, mode %s\n",
                  static_cast<unsigned long>(g_loop.counter(ql::StatusCounter::Periods)),
                  ql::safety_mode_name(g_loop.mode()));
  for (std::size_t i = 0; i < ql::kNumStatusCounters; ++i) {
    hal::log_printf("quadfx-fw: counter %s=%lu\n",
                    ql::status_counter_name(static_cast<ql::StatusCounter>(i)),
                    static_cast<unsigned long>(g_loop.counters()[i]));
  }
  hal::log_printf("quadfx-fw: uart rx_overruns=%lu ring_overflows=%lu\n",
                  static_cast<unsigned long>(g_uart0.rx_overruns()),
                  static_cast<unsigned long>(g_uart0.ring_overflows()));
  hal::log_printf("quadfx-fw: stack_high_water_bytes=%lu of %lu\n",
                  static_cast<unsigned long>(hal::stack_high_water_bytes()),
                  static_cast<unsigned long>(hal::stack_size_bytes()));
  hal::exit(0);
}
