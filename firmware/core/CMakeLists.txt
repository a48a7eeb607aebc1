# Portable controller core (host and board): gait clock, contact schedule, kinematics,
# foothold, state estimate, reference gait controller, observation builder, policy plumbing.
# No Bullet, no heap, no exceptions, no RTTI, no <iostream>; Eigen fixed-size only.
file(GLOB QUADFX_FW_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(quadfx_fw_core STATIC ${QUADFX_FW_CORE_SOURCES})
add_library(quadfx::fw_core ALIAS quadfx_fw_core)
# No networks: a firmware names its own generated models as the controllers' template arguments
# (the shipped ones are the optional quadfx::weights, weights/CMakeLists.txt).
target_include_directories(quadfx_fw_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(quadfx_fw_core PUBLIC quadfx::kernels quadfx_eigen
  PRIVATE quadfx_embedded_flags quadfx_warnings)
set_target_properties(quadfx_fw_core PROPERTIES EXPORT_NAME fw_core)
# Position-independent so the host can link it into shared objects too (harmless on the board).
if(NOT CMAKE_CROSSCOMPILING)
  set_target_properties(quadfx_fw_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()
