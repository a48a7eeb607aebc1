# Target tests: firmware images run in QEMU (label "target"); only in cross builds.
if(NOT CMAKE_CROSSCOMPILING)
  return()
endif()
include(QuadfxTarget)

quadfx_add_firmware(quadfx-target-selftest SOURCES test_selftest.cpp)
quadfx_add_target_test(quadfx-target-selftest TEST_NAME target.selftest TIMEOUT 60)

# The kernel tests and benchmarks keep their golden vectors and buffers in RAM (240 KB and
# more): built for the MPS2 boards (4 MiB), not for a board with less (QUADFX_BOARD_RAM_BYTES,
# set by its board.cmake: the stm32f405 has 128 KiB; the same Cortex-M4F core runs them on
# mps2-an386).
set(_big_ram ON)
if(DEFINED QUADFX_BOARD_RAM_BYTES AND QUADFX_BOARD_RAM_BYTES LESS 1048576)
  set(_big_ram OFF)
  message(STATUS "target.kernels(_small), target.bench(_small): not built for ${QUADFX_BOARD} (${QUADFX_BOARD_RAM_BYTES} bytes of RAM)")
endif()

# Kernels: the host's golden vectors bit-exact on the board, DSP path == portable path; the same
# on the size-optimised kernels (QUADFX_KERNELS_SMALL: looped instead of fully unrolled int16
# chunks).
if(_big_ram)
  quadfx_add_firmware(quadfx-target-kernels SOURCES test_kernels.cpp LIBS quadfx::kernels)
  target_include_directories(quadfx-target-kernels PRIVATE ${PROJECT_SOURCE_DIR}/tests/kernels)
  quadfx_add_target_test(quadfx-target-kernels TEST_NAME target.kernels TIMEOUT 300)
  quadfx_add_firmware(quadfx-target-kernels-small SOURCES test_kernels.cpp LIBS quadfx::kernels)
  target_include_directories(quadfx-target-kernels-small PRIVATE ${PROJECT_SOURCE_DIR}/tests/kernels)
  target_compile_definitions(quadfx-target-kernels-small PRIVATE QUADFX_KERNELS_SMALL)
  quadfx_add_target_test(quadfx-target-kernels-small TEST_NAME target.kernels_small TIMEOUT 300)
endif()

# The failure paths of the infrastructure itself.
quadfx_add_firmware(quadfx-target-canary-fail SOURCES canary_fail.cpp)
quadfx_add_target_test(quadfx-target-canary-fail TEST_NAME target.harness_reports_failure TIMEOUT 60)
set_tests_properties(target.harness_reports_failure PROPERTIES WILL_FAIL TRUE)

quadfx_add_firmware(quadfx-target-canary-overflow SOURCES canary_overflow.cpp)
quadfx_add_target_test(quadfx-target-canary-overflow TEST_NAME target.harness_fails_unregistered TIMEOUT 60)
set_tests_properties(target.harness_fails_unregistered PROPERTIES WILL_FAIL TRUE)

quadfx_add_firmware(quadfx-target-canary-fault SOURCES canary_fault.cpp)
if(QUADFX_QEMU_SYSTEM_ARM)
  add_test(NAME target.fault_handler_reports
    COMMAND ${QUADFX_QEMU_SYSTEM_ARM} -M ${QUADFX_BOARD} -nographic
            -semihosting-config enable=on,target=native
            -kernel $<TARGET_FILE:quadfx-target-canary-fault> -icount shift=0)
  # UDF escalates to HardFault (UsageFault is not enabled separately): the handler prints it.
  set_tests_properties(target.fault_handler_reports PROPERTIES LABELS target TIMEOUT 60
    PASS_REGULAR_EXPRESSION "\\*\\*\\* HardFault: pc=0x[0-9a-f]+ .*CFSR=0x00010000")
endif()

quadfx_add_firmware(quadfx-target-canary-heap SOURCES canary_heap.cpp)
set_target_properties(quadfx-target-canary-heap PROPERTIES EXCLUDE_FROM_ALL TRUE)
add_test(NAME target.link_forbids_heap
  COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target quadfx-target-canary-heap)
# Passes only when the link fails for the right reason (ctest ignores the exit code here).
set_tests_properties(target.link_forbids_heap PROPERTIES LABELS target TIMEOUT 120
  PASS_REGULAR_EXPRESSION "undefined reference to .__wrap_malloc")

# Instruction counts under -icount (figures, not a timed test).
if(_big_ram)
  quadfx_add_firmware(quadfx-bench-target SOURCES bench_target.cpp LIBS quadfx::kernels)
  quadfx_add_target_test(quadfx-bench-target TEST_NAME target.bench TIMEOUT 300 ICOUNT_SHIFT 0)
  quadfx_add_firmware(quadfx-bench-target-small SOURCES bench_target.cpp LIBS quadfx::kernels)
  target_compile_definitions(quadfx-bench-target-small PRIVATE QUADFX_KERNELS_SMALL)
  quadfx_add_target_test(quadfx-bench-target-small TEST_NAME target.bench_small TIMEOUT 300 ICOUNT_SHIFT 0)
endif()

# The board's own target tests (its drivers, free-running periods, preemption).
if(EXISTS ${PROJECT_SOURCE_DIR}/tests/target/${QUADFX_BOARD_DIR}/CMakeLists.txt)
  add_subdirectory(${QUADFX_BOARD_DIR})
endif()
