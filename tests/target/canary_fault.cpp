// Executes an undefined instruction on purpose: the fault handler must print the fault and
// the registers and exit non-zero (test target.fault_handler_reports).
#include "quadfx/hal/board.hpp"

int main() {
  quadfx::hal::log_write("about to execute udf\n");
  __builtin_trap();
  quadfx::hal::log_write("not reached\n");
  return 0;
}
