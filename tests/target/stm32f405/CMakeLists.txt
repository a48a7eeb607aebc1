# Target tests of the stm32f405 board (QEMU netduinoplus2): the frame hand-over under random
# preemption, and free-running periods from a TIM2 interrupt.
include(QuadfxTarget)
foreach(t preempt free_running)
  string(REPLACE "_" "-" _name quadfx-target-${t})
  quadfx_add_firmware(${_name} SOURCES ${t}.cpp LIBS quadfx::app quadfx::drivers STACK_SIZE 16384)
  if(t STREQUAL "free_running")  # runs the shipped networks (quadfx/app/board_controller.hpp)
    target_link_libraries(${_name} PRIVATE quadfx::weights)
  endif()
  target_include_directories(${_name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/target)
  target_link_libraries(${_name} PRIVATE quadfx_warnings)
endforeach()
quadfx_add_target_test(quadfx-target-preempt TEST_NAME target.stm32.preempt_no_torn_frame TIMEOUT 300)
# sleep=off: while the thread waits in WFI the emulator's clock jumps to the next timer
# interrupt, so 20 s of periods take a few seconds.
add_test(NAME target.stm32.free_running_50hz
  COMMAND ${QUADFX_QEMU_SYSTEM_ARM} -M ${QUADFX_BOARD} -nographic -semihosting-config enable=on,target=native
          -kernel $<TARGET_FILE:quadfx-target-free-running> -icount shift=0,sleep=off)
set_tests_properties(target.stm32.free_running_50hz PROPERTIES LABELS target TIMEOUT 300
  FAIL_REGULAR_EXPRESSION "\\*\\*\\* (HardFault|MemManage|BusFault|UsageFault|unexpected interrupt)")
