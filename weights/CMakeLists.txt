# The networks shipped with quadfx: quadfx-codegen's committed output (generated/quadfx/weights),
# compiled for host and target alike.
#   quadfx_weights          (quadfx::weights) the trained policy and estimator, the decision table
#                           and the controllers built on them (quadfx/fw/deployed_models.hpp).
#                           Optional (QUADFX_BUILD_WEIGHTS): the core and the loop never link it.
#   quadfx_example_weights  the seeded example networks, for the tests of the code generator and
#                           the loop only (never installed).
set(_gen ${CMAKE_CURRENT_SOURCE_DIR}/generated/quadfx/weights)
add_library(quadfx_weights STATIC ${_gen}/policy.cpp ${_gen}/estimator.cpp src/deployed_models.cpp)
add_library(quadfx::weights ALIAS quadfx_weights)
target_include_directories(quadfx_weights PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/generated>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(quadfx_weights PUBLIC quadfx::kernels quadfx::fw_core PRIVATE quadfx_embedded_flags)
set_target_properties(quadfx_weights PROPERTIES EXPORT_NAME weights)
# What the package installs of this folder (cmake/QuadfxPackage.cmake).
set(QUADFX_WEIGHTS_HEADERS
  ${_gen}/policy.hpp ${_gen}/policy.golden.hpp ${_gen}/estimator.hpp ${_gen}/estimator.golden.hpp
  ${_gen}/decision_table.hpp
  CACHE INTERNAL "Headers of the shipped networks")

if(NOT QUADFX_BUILD_TESTS)
  return()
endif()
add_library(quadfx_example_weights STATIC ${_gen}/example_policy.cpp ${_gen}/example_estimator.cpp)
target_include_directories(quadfx_example_weights PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/generated)
target_link_libraries(quadfx_example_weights PUBLIC quadfx::kernels PRIVATE quadfx_embedded_flags)
