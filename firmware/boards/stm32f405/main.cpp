// quadfx-fw on the stm32f405 (QEMU -M netduinoplus2): the control loop over USART1.
//
// Contexts (firmware/app/README.md, "Contexts"):
//   USART1 interrupt (priority 0x40): received bytes into the driver's ring, nothing else.
//   thread: decodes the ring (ControlLoop::receive: each Sync frame runs a period, lock-step
//           host-in-the-loop) and drains the transmit ring the period filled to USART1.
// Free running (a TIM2-5 interrupt starting the periods, the period in PendSV, frames from
// the USART interrupt): tests/target/stm32f405/free_running.cpp, the same parts.
//
// At start the board sends one 0x00 byte when it is ready to receive (quadfx-hil waits for
// it). A Sync frame with kSyncFlagStop ends the session: the board prints its counters and stack
// high-water mark through semihosting and exits with status 0.
#include <cstddef>
#include <cstdint>

#include "quadfx/app/board_controller.hpp"
#include "quadfx/app/control_loop.hpp"
#include "quadfx/app/firmware_session.hpp"
#include "quadfx/app/tx_ring.hpp"
#include "quadfx/boards/stm32f405.hpp"
#include "quadfx/drivers/stm32f4.hpp"
#include "quadfx/fw/robot.hpp"
#include "quadfx/hal/board.hpp"

namespace {

namespace app = quadfx::app;
namespace fw = quadfx::fw;
namespace hal = quadfx::hal;
namespace ql = quadfx::link;
namespace st = quadfx::drivers::stm32;
namespace board = quadfx::boards::stm32f405;

constexpr std::uint8_t kUsartPriority = 0x40u;

st::Usart g_usart1(st::kUsart1Base);
app::BoardController g_controller;
app::TxRing<2048> g_tx;  // one period's Actuation + Telemetry frames are 600 bytes
app::ControlLoop g_loop(g_controller, fw::kGo1, &app::TxRing<2048>::tx, &g_tx);

void drain_tx() {
  std::uint8_t b;
  while (g_tx.pop(b)) g_usart1.write_byte(b);
}

}  // namespace

// Every external interrupt lands here (boards/common/startup.cpp); only USART1 is enabled.
extern "C" void quadfx_irq_handler() {
  if (st::active_exception() == 16u + static_cast<unsigned>(st::kUsart1Irq)) g_usart1.on_irq();
}

int main() {
  hal::stack_paint();
  g_usart1.init(board::apb2_clock_hz(), board::kLinkBaud);  // (enabled already by board_init)
  g_loop.set_counter(&app::counter32);  // SysTick; lock-step: the thread only
  g_loop.set_network_trace(&app::network_trace<app::BoardController>, &g_controller);
  hal::log_printf("quadfx-fw: board %s, clocks %s (core %lu Hz, timers %lu Hz), controller %s, link protocol v%u, USART1 lock-step\n",
                  hal::board_name(), board::clock_source(), static_cast<unsigned long>(board::core_clock_hz()),
                  static_cast<unsigned long>(board::timer_clock_hz()), app::kBoardControllerName,
                  static_cast<unsigned>(ql::kProtocolVersion));
  app::boot_self_test(g_loop);
  g_usart1.enable_rx_irq(st::kUsart1Irq, kUsartPriority);
  // Ready: a lone 0x00 (an empty frame to the link). QEMU's USART drops the bytes that arrive
  // before the firmware enabled it; quadfx-hil waits for this byte before its first frame.
  g_usart1.write_byte(0x00);
  std::uint8_t rx[256];
  while (!g_loop.stop_requested()) {
    g_usart1.wait_for_delimiter();
    const std::size_t n = g_usart1.ring_read(rx, sizeof rx);
    if (n != 0) g_loop.receive(rx, n);
    drain_tx();
  }
  drain_tx();
  app::log_session_counters(g_loop);
  hal::log_printf("quadfx-fw: uart rx_overruns=%lu ring_overflows=%lu tx_dropped=%lu\n",
                  static_cast<unsigned long>(g_usart1.rx_overruns()),
                  static_cast<unsigned long>(g_usart1.ring_overflows()), static_cast<unsigned long>(g_tx.dropped()));
  app::log_stack_high_water();
  hal::exit(0);
}
