# Board support: startup, linker script, semihosting log/exit, SysTick counter (QEMU MPS2
# boards when cross compiling), or the host stand-in. Target: quadfx::hal (= quadfx_board).
if(CMAKE_CROSSCOMPILING)
  # QUADFX_BOARD names the board (the QEMU machine, the image's board record); its folder is
  # QUADFX_BOARD_DIR (default: the same name). A folder with a board.cmake builds quadfx_board
  # itself (its chip's linker script and vector table size); the others are MPS2 boards.
  set(QUADFX_BOARD_DIR "${QUADFX_BOARD}" CACHE STRING "Board folder under firmware/boards")
  set(_board_dir ${CMAKE_CURRENT_SOURCE_DIR}/${QUADFX_BOARD_DIR})
  if(NOT EXISTS ${_board_dir}/board.cpp)
    message(FATAL_ERROR "QUADFX_BOARD_DIR=${QUADFX_BOARD_DIR}: no firmware/boards/${QUADFX_BOARD_DIR}/board.cpp "
                        "(boards: mps2-an386, mps2-an500, mps2-an505, mps3-an547, stm32f405)")
  endif()
  # Where the board scripts find common/sections.ld (the sections every memory map shares).
  set(QUADFX_BOARD_LINKER_DIR ${CMAKE_CURRENT_SOURCE_DIR}/common CACHE INTERNAL "Where the board scripts find sections.ld")
  if(EXISTS ${_board_dir}/board.cmake)
    include(${_board_dir}/board.cmake)
  else()
    add_library(quadfx_board STATIC
      ${CMAKE_CURRENT_SOURCE_DIR}/common/startup.cpp
      ${CMAKE_CURRENT_SOURCE_DIR}/common/common.cpp
      ${_board_dir}/board.cpp)
    target_include_directories(quadfx_board PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common)
    target_compile_definitions(quadfx_board PRIVATE QUADFX_BOARD_NAME="${QUADFX_BOARD}")
    # The board's own memory map (board.ld) or the MPS2 one; both INCLUDE common/sections.ld.
    set(_board_ld ${CMAKE_CURRENT_SOURCE_DIR}/common/mps2.ld)
    if(EXISTS ${_board_dir}/board.ld)
      set(_board_ld ${_board_dir}/board.ld)
    endif()
    set(QUADFX_BOARD_LINKER_SCRIPT ${_board_ld} CACHE INTERNAL "Linker script of the QEMU board")
  endif()
else()
  add_library(quadfx_board STATIC ${CMAKE_CURRENT_SOURCE_DIR}/host/board.cpp)
endif()
target_link_libraries(quadfx_board PUBLIC quadfx_hal_api
  PRIVATE $<BUILD_INTERFACE:quadfx_hal_format> quadfx_embedded_flags quadfx_warnings)
add_library(quadfx::hal ALIAS quadfx_board)
