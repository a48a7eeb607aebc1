// Board mps2-an505: Cortex-M33 (MPS2 AN505, DSP extension, single-precision FPU) under qemu-system-arm -M mps2-an505.
// Clocks: QEMU models a fixed 20 MHz processor clock (SysTick counts at it; the target
// tests calibrate instructions per tick, tests/target/icount.hpp); nothing to configure. The
// FPU is enabled by the reset handler; here the SysTick counter is started. The core runs in
// the Secure state (QEMU boots it there); the image is linked to the board's Secure memory
// aliases (board.ld).
#include "quadfx/hal/board.hpp"

namespace quadfx::hal {
void counter_init() noexcept;

void board_init() noexcept { counter_init(); }

const char* board_name() noexcept { return "mps2-an505"; }
}  // namespace quadfx::hal
