# Board stm32f405 (STM32F405RG, Cortex-M4F), the chip of QEMU's netduinoplus2: the common
# Cortex-M startup and semihosting log with this chip's vector table size (82 interrupts),
# its linker script (1 MiB flash, 128 KiB SRAM, 64 KiB CCM), clocks and SysTick counter
# (board.cpp). Included by firmware/boards/CMakeLists.txt with _board_dir set.
add_library(quadfx_board STATIC
  ${CMAKE_CURRENT_SOURCE_DIR}/common/startup.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/common/common.cpp
  ${_board_dir}/board.cpp)
target_include_directories(quadfx_board PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_include_directories(quadfx_board PUBLIC $<BUILD_INTERFACE:${_board_dir}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(quadfx_board PRIVATE quadfx::drivers)  # clocks, the timer it measures
target_compile_definitions(quadfx_board PRIVATE QUADFX_BOARD_NAME="${QUADFX_BOARD}" QUADFX_NUM_IRQ=82)
set(QUADFX_BOARD_LINKER_SCRIPT ${_board_dir}/stm32f405.ld CACHE INTERNAL "Linker script of the board")
set(QUADFX_BOARD_RAM_BYTES 131072 CACHE INTERNAL "SRAM of the board: .data, .bss and the stack")
target_compile_definitions(quadfx_board PUBLIC "QUADFX_COUNTER_NS_PER_TICK=(1e9 / 168e6)")  # SysTick on the core clock
