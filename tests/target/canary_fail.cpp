// A firmware test that fails on purpose: target.harness_reports_failure expects QEMU to exit
// non-zero, which proves the failure path (harness -> semihosting exit status -> CTest).
#include "harness.hpp"

QFX_TEST(passes) { QFX_CHECK_EQ(1 + 1, 2); }
QFX_TEST(fails_on_purpose) { QFX_CHECK_EQ(2 + 2, 5); }

int main() { return qfx_test::run_all("canary"); }
