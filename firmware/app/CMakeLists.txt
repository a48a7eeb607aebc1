# The board's control loop (link in -> safety -> controller -> clamps -> link out), portable:
# built for the host (tests, HIL reference) and for the boards.
add_library(quadfx_app STATIC src/safety.cpp src/failsafe_ladder.cpp src/frame_intake.cpp src/control_loop.cpp)
add_library(quadfx::app ALIAS quadfx_app)
target_include_directories(quadfx_app PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
set_target_properties(quadfx_app PROPERTIES EXPORT_NAME app)
target_link_libraries(quadfx_app PUBLIC quadfx::link quadfx::fw_core
  PRIVATE quadfx_embedded_flags quadfx_warnings)

# The board firmware ELF: the loop over the board's UART (cross builds with a board): the
# MPS2 boards' CMSDK UART0 (board/main.cpp), or a board folder's own main.cpp.
# They run the shipped networks (quadfx::weights); quadfx/app/board_controller.hpp names them.
if(CMAKE_CROSSCOMPILING AND QUADFX_BUILD_IMAGES AND TARGET quadfx_weights AND TARGET quadfx::drivers
   AND QUADFX_BOARD_LINKER_SCRIPT)
  include(QuadfxTarget)
  set(_fw_main board/main.cpp)
  if(EXISTS ${PROJECT_SOURCE_DIR}/firmware/boards/${QUADFX_BOARD_DIR}/main.cpp)
    set(_fw_main ${PROJECT_SOURCE_DIR}/firmware/boards/${QUADFX_BOARD_DIR}/main.cpp)
  endif()
  quadfx_add_firmware(quadfx-fw SOURCES ${_fw_main} LIBS quadfx::app quadfx::weights quadfx::drivers
    STACK_SIZE 16384)
  target_link_libraries(quadfx-fw PRIVATE quadfx_warnings)
  target_link_options(quadfx-fw PRIVATE -Wl,--print-memory-usage)
  # The same firmware with the reference gait alone (no network): a walking baseline for HIL.
  quadfx_add_firmware(quadfx-fw-reference SOURCES ${_fw_main} LIBS quadfx::app quadfx::weights quadfx::drivers
    STACK_SIZE 16384)
  target_compile_definitions(quadfx-fw-reference PRIVATE QUADFX_FW_REFERENCE=1)
  target_link_libraries(quadfx-fw-reference PRIVATE quadfx_warnings)
  target_link_options(quadfx-fw-reference PRIVATE -Wl,--print-memory-usage)
endif()
