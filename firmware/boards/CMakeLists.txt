# Board support: startup, linker script, semihosting log/exit, SysTick counter (QEMU MPS2
# boards when cross compiling), or the host stand-in. Target: quadfx::hal (= quadfx_board).
if(CMAKE_CROSSCOMPILING)
  set(_board_dir ${CMAKE_CURRENT_SOURCE_DIR}/${QUADFX_BOARD})
  if(NOT EXISTS ${_board_dir}/board.cpp)
    message(FATAL_ERROR "QUADFX_BOARD=${QUADFX_BOARD}: no firmware/boards/${QUADFX_BOARD}/board.cpp "
                        "(boards: mps2-an386, mps2-an500)")
  endif()
  add_library(quadfx_board STATIC
    ${CMAKE_CURRENT_SOURCE_DIR}/common/startup.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/common/common.cpp
    ${_board_dir}/board.cpp)
  target_include_directories(quadfx_board PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/common)
  target_compile_definitions(quadfx_board PRIVATE QUADFX_BOARD_NAME="${QUADFX_BOARD}")
  set(QUADFX_BOARD_LINKER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/common/mps2.ld
      CACHE INTERNAL "Linker script of the QEMU MPS2 boards")
else()
  add_library(quadfx_board STATIC ${CMAKE_CURRENT_SOURCE_DIR}/host/board.cpp)
endif()
target_link_libraries(quadfx_board PUBLIC quadfx_hal_api
  PRIVATE $<BUILD_INTERFACE:quadfx_hal_format> quadfx_embedded_flags quadfx_warnings)
add_library(quadfx::hal ALIAS quadfx_board)
