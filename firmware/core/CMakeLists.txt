# Portable controller core: no Bullet, no heap, no exceptions, no RTTI.
file(GLOB QUADFX_FW_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(quadfx_fw_core STATIC ${QUADFX_FW_CORE_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/src/robot.cpp)
add_library(quadfx::fw_core ALIAS quadfx_fw_core)
target_include_directories(quadfx_fw_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(quadfx_fw_core PUBLIC quadfx::kernels quadfx::weights quadfx_eigen
  PRIVATE quadfx_embedded_flags quadfx_warnings)
