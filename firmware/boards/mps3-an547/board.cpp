// Board mps3-an547: Cortex-M55 (MPS3 AN547, Helium/MVE, FPU) under qemu-system-arm -M mps3-an547.
// Clocks: QEMU models a fixed 32 MHz processor clock (SysTick counts at it; the target
// tests calibrate instructions per tick, tests/target/icount.hpp); nothing to configure. The
// FPU is enabled by the reset handler; here the SysTick counter is started. The core runs in
// the Secure state (QEMU boots it there); the image is linked to the board's Secure memory
// aliases (board.ld).
#include "quadfx/hal/board.hpp"

namespace quadfx::hal {
void counter_init() noexcept;

void board_init() noexcept { counter_init(); }

const char* board_name() noexcept { return "mps3-an547"; }
}  // namespace quadfx::hal
