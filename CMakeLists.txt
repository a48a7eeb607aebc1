# quadfx — fixed-point adaptive quadruped controller.
# One tree builds the host tools (codegen, simulator, trainer, tests, benchmarks) and the
# Cortex-M firmware images; the preset decides which (see CMakePresets.json).
#
# Also a CMake package: `cmake --install` writes <prefix>/lib/cmake/quadfx/quadfxConfig.cmake (find_package(quadfx
# COMPONENTS kernels codegen core app weights)), and the tree works as a sub-project
# (add_subdirectory / FetchContent): then tests, benchmarks, the simulator and the firmware
# images are left out by default and no setting of the parent is changed (cmake/QuadfxPackage.cmake).
cmake_minimum_required(VERSION 3.22)
project(quadfx VERSION 0.1.0 LANGUAGES C CXX ASM)

# Options default to "on" only when quadfx is the top-level project.
option(QUADFX_BUILD_TESTS "Build quadfx's tests and benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(QUADFX_BUILD_SIM "Build the Bullet simulator, HIL bridge and trainer (host)" ${PROJECT_IS_TOP_LEVEL})
option(QUADFX_BUILD_IMAGES "Build quadfx's own firmware images (cross builds)" ${PROJECT_IS_TOP_LEVEL})
option(QUADFX_BUILD_WEIGHTS "Build the shipped networks (quadfx::weights)" ON)
option(QUADFX_INSTALL "Generate the install rules and the package files" ${PROJECT_IS_TOP_LEVEL})

# Directory-scoped: the parent of a sub-project keeps its own values.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(PROJECT_IS_TOP_LEVEL)
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(QuadfxCommon)

if(QUADFX_BUILD_TESTS)
  enable_testing()
endif()

# QUADFX_SKIP: areas to leave out of this build tree, e.g. -DQUADFX_SKIP="host_sim;train"
# (areas: codegen host_sim train, and test areas kernels codegen firmware link sim train target).
set(QUADFX_SKIP "" CACHE STRING "Areas to leave out of this build (semicolon list)")

add_subdirectory(kernels)
if(TARGET quadfx_eigen)  # the firmware needs Eigen (QuadfxCommon.cmake)
  if(QUADFX_BUILD_WEIGHTS)
    add_subdirectory(weights)
  endif()
  add_subdirectory(firmware)
endif()
if(NOT CMAKE_CROSSCOMPILING)
  set(_quadfx_host_areas codegen)
  if(QUADFX_BUILD_SIM AND TARGET quadfx_eigen)
    list(APPEND _quadfx_host_areas host_sim)
  endif()
  foreach(area IN LISTS _quadfx_host_areas)
    if(NOT area IN_LIST QUADFX_SKIP)
      add_subdirectory(${area})
    endif()
  endforeach()
endif()
if(QUADFX_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(QUADFX_INSTALL)
  include(QuadfxPackage)
endif()

quadfx_print_summary()
