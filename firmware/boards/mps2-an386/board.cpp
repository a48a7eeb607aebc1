// Board mps2-an386: Cortex-M4F (MPS2 AN386) under qemu-system-arm -M mps2-an386.
// Clocks: QEMU models a fixed 25 MHz processor clock; nothing to configure. The FPU is
// enabled by the reset handler; here the SysTick counter is started.
#include "quadfx/hal/board.hpp"

namespace quadfx::hal {
void counter_init() noexcept;

void board_init() noexcept { counter_init(); }

const char* board_name() noexcept { return "mps2-an386"; }
}  // namespace quadfx::hal
