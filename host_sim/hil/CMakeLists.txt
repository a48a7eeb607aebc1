# Host-in-the-loop bridge: QEMU board (or the same loop on the host) <-> Bullet world over the
# serial link. Library quadfx_hil (run_hil, hil_main) and the executable quadfx-hil;
# `quadfx-sim hil` forwards to quadfx::hil::hil_main when the simulator links quadfx::hil.
add_library(quadfx_hil STATIC src/board.cpp src/hil.cpp src/report.cpp src/cli.cpp)
add_library(quadfx::hil ALIAS quadfx_hil)
target_include_directories(quadfx_hil PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(quadfx_hil PUBLIC quadfx::sim quadfx::app quadfx::link PRIVATE CLI11::CLI11 quadfx_warnings)

add_executable(quadfx-hil src/main.cpp)
target_link_libraries(quadfx-hil PRIVATE quadfx_hil quadfx_warnings)
quadfx_note_component("hil" "built" "(quadfx-hil; firmware ELFs from the cortex-m4 / cortex-m7 presets)")
