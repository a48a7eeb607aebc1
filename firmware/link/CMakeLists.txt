# Serial link protocol (COBS + CRC-32 framed, little-endian fixed layouts): one definition for
# the board firmware and the host bridge. Portable, no heap, no exceptions.
add_library(quadfx_link STATIC src/cobs.cpp src/protocol.cpp)
add_library(quadfx::link ALIAS quadfx_link)
target_include_directories(quadfx_link PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Only the contract headers of the core (types.hpp, robot.hpp) and the failsafe ladder's mode
# (quadfx/app/safety_mode.hpp, dependency free) are used.
target_include_directories(quadfx_link PUBLIC ${PROJECT_SOURCE_DIR}/firmware/core/include
  ${PROJECT_SOURCE_DIR}/firmware/app/include)
target_link_libraries(quadfx_link PRIVATE quadfx_embedded_flags quadfx_warnings)
