# The HAL surface (quadfx/hal/board.hpp) and its board-independent parts (log formatting).
# The board library (firmware/boards) implements the rest for QUADFX_BOARD (or the host).
add_library(quadfx_hal_api INTERFACE)
target_include_directories(quadfx_hal_api INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
set_target_properties(quadfx_hal_api PROPERTIES EXPORT_NAME hal_api)

add_library(quadfx_hal_format OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/src/format.cpp)
target_link_libraries(quadfx_hal_format PRIVATE quadfx_hal_api quadfx_embedded_flags quadfx_warnings)
