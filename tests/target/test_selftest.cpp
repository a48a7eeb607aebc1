// Target self-test: startup (.data copied, .bss zeroed, constructors run), FPU, the log
// formatter, the SysTick counter, and the harness itself.
#include <cstring>

#include "harness.hpp"
#include "quadfx/hal/board.hpp"

namespace {
int g_data = 1234;  // .data
int g_bss;          // .bss
struct Ctor {
  int v = 0;
  Ctor() noexcept { v = 42; }
} g_ctor;
volatile float g_f = 1.5f;
}  // namespace

QFX_TEST(startup_copies_data_zeroes_bss_runs_constructors) {
  QFX_CHECK_EQ(g_data, 1234);
  QFX_CHECK_EQ(g_bss, 0);
  QFX_CHECK_EQ(g_ctor.v, 42);
}

QFX_TEST(fpu_enabled) {
  volatile float a = g_f;
  volatile float b = a * 3.0f + 0.25f;
  QFX_CHECK(b == 4.75f);
}

QFX_TEST(log_format) {
  char buf[64];
  quadfx::hal::format(buf, sizeof buf, "%d|%5u|%-3d|%04x|%s|%lld|%.3f", -12, 7u, 5, 0xabu, "x",
                      -123456789012LL, -2.5004);
  QFX_CHECK(std::strcmp(buf, "-12|    7|5  |00ab|x|-123456789012|-2.500") == 0);
  char small[4];
  quadfx::hal::format(small, sizeof small, "%d", 123456);
  QFX_CHECK(std::strcmp(small, "123") == 0);
}

QFX_TEST(counter_counts_instructions) {
  const std::uint32_t t0 = quadfx::hal::counter_now();
  volatile int sink = 0;
  for (int i = 0; i < 10000; ++i) sink = sink + i;
  const std::uint32_t t1 = quadfx::hal::counter_now();
  const std::uint32_t ticks = quadfx::hal::counter_elapsed(t0, t1);
  quadfx::hal::log_printf("  10000-iteration loop: %u ticks\n", static_cast<unsigned>(ticks));
  QFX_CHECK(ticks > 100);      // > 4000 instructions at icount shift 0
  QFX_CHECK(ticks < 100000);
}

int main() { return qfx_test::run_all("selftest"); }
