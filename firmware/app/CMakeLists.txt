# The board's control loop (link in -> safety -> controller -> clamps -> link out), portable:
# built for the host (tests, HIL reference) and for the boards.
add_library(quadfx_app STATIC src/safety.cpp src/control_loop.cpp)
add_library(quadfx::app ALIAS quadfx_app)
target_include_directories(quadfx_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(quadfx_app PUBLIC quadfx::link quadfx::fw_core
  PRIVATE quadfx_embedded_flags quadfx_warnings)
