# Serial link protocol (COBS + CRC-32 framed, little-endian fixed layouts): one definition for
# the board firmware and the host bridge. Portable, no heap, no exceptions.
add_library(quadfx_link STATIC src/cobs.cpp src/protocol.cpp)
add_library(quadfx::link ALIAS quadfx_link)
target_include_directories(quadfx_link PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
# Only the contract headers of the core (types.hpp, robot.hpp) and the failsafe ladder's mode
# (quadfx/app/safety_mode.hpp, dependency free) are used.
target_include_directories(quadfx_link PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/firmware/core/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/firmware/app/include>)
target_compile_features(quadfx_link PUBLIC cxx_std_17)
set_target_properties(quadfx_link PROPERTIES EXPORT_NAME link)
target_link_libraries(quadfx_link PRIVATE quadfx_embedded_flags quadfx_warnings)
