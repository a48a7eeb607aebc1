// Tiny on-board test harness: no heap, static registration (a test past kMaxTests fails the
// run instead of vanishing), one fixed summary line
//   "quadfx-target-test: <N> passed, <M> failed"
// and exit status 0 / 1 (QEMU's exit code, which CTest reads). Also runs on the host board.
#pragma once

#include <cstdint>

#include "quadfx/hal/board.hpp"

namespace qfx_test {

using TestFn = void (*)();

struct Registry {
  static constexpr int kMaxTests = 128;
  const char* names[kMaxTests];
  TestFn fns[kMaxTests];
  int count;
  int dropped;  // tests that found the registry full: the run fails
  int current_failures;
  int total_checks;
};

inline Registry& registry() noexcept {
  static Registry r;  // zero-initialised before any constructor runs
  return r;
}

struct Register {
  Register(const char* name, TestFn fn) noexcept {
    Registry& r = registry();
    if (r.count < Registry::kMaxTests) {
      r.names[r.count] = name;
      r.fns[r.count] = fn;
      ++r.count;
    } else {
      ++r.dropped;  // reported and failed by run_all
    }
  }
};

inline void fail(const char* file, int line, const char* what) noexcept {
  Registry& r = registry();
  if (r.current_failures < 5) quadfx::hal::log_printf("  FAILED %s:%d: %s\n", file, line, what);
  ++r.current_failures;
}

inline bool check(bool ok, const char* file, int line, const char* what) noexcept {
  ++registry().total_checks;
  if (!ok) fail(file, line, what);
  return ok;
}

inline bool check_eq(long long a, long long b, const char* file, int line, const char* ea,
                     const char* eb) noexcept {
  ++registry().total_checks;
  if (a == b) return true;
  Registry& r = registry();
  if (r.current_failures < 5)
    quadfx::hal::log_printf("  FAILED %s:%d: %s == %s (%lld vs %lld)\n", file, line, ea, eb, a, b);
  ++r.current_failures;
  return false;
}

/// Runs every registered test; prints one line per test and the summary line.
inline int run_all(const char* suite) noexcept {
  Registry& r = registry();
  int passed = 0, failed = 0;
  quadfx::hal::log_printf("quadfx-target-test %s on %s: %d tests\n", suite, quadfx::hal::board_name(), r.count);
  for (int i = 0; i < r.count; ++i) {
    r.current_failures = 0;
    r.fns[i]();
    if (r.current_failures == 0) {
      ++passed;
      quadfx::hal::log_printf("[  OK  ] %s\n", r.names[i]);
    } else {
      ++failed;
      quadfx::hal::log_printf("[ FAIL ] %s (%d failed checks)\n", r.names[i], r.current_failures);
    }
  }
  if (r.dropped > 0) {
    quadfx::hal::log_printf("[ FAIL ] %d tests not registered: more than Registry::kMaxTests = %d\n", r.dropped,
                            Registry::kMaxTests);
    failed += r.dropped;
  }
  quadfx::hal::log_printf("quadfx-target-test: %d passed, %d failed (%d checks)\n", passed, failed,
                          r.total_checks);
  return failed == 0 ? 0 : 1;
}

}  // namespace qfx_test

#define QFX_TEST(name)                                                   \
  static void qfx_test_##name();                                         \
  static const qfx_test::Register qfx_test_reg_##name(#name, qfx_test_##name); \
  static void qfx_test_##name()

#define QFX_CHECK(cond) qfx_test::check(static_cast<bool>(cond), __FILE__, __LINE__, #cond)
#define QFX_CHECK_EQ(a, b) \
  qfx_test::check_eq(static_cast<long long>(a), static_cast<long long>(b), __FILE__, __LINE__, #a, #b)
