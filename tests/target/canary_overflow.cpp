// More tests than the harness registry holds, all passing: target.harness_fails_unregistered
// expects QEMU to exit non-zero (a test that cannot be registered fails the run).
#include "harness.hpp"

#define QFX_PASS(n) QFX_TEST(passes_##n) { QFX_CHECK_EQ(1 + 1, 2); }
#define QFX_PASS8(n) QFX_PASS(n##0) QFX_PASS(n##1) QFX_PASS(n##2) QFX_PASS(n##3) \
  QFX_PASS(n##4) QFX_PASS(n##5) QFX_PASS(n##6) QFX_PASS(n##7)
QFX_PASS8(a) QFX_PASS8(b) QFX_PASS8(c) QFX_PASS8(d) QFX_PASS8(e) QFX_PASS8(f) QFX_PASS8(g) QFX_PASS8(h)
QFX_PASS8(i) QFX_PASS8(j) QFX_PASS8(k) QFX_PASS8(l) QFX_PASS8(m) QFX_PASS8(n) QFX_PASS8(o) QFX_PASS8(p)
QFX_PASS(q0)  // 129 tests

int main() { return qfx_test::run_all("overflow canary"); }
