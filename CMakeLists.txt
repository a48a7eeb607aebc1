# quadfx — fixed-point adaptive quadruped controller.
# One tree builds the host tools (codegen, simulator, trainer, tests, benchmarks) and the
# Cortex-M firmware images; the preset decides which (see CMakePresets.json).
cmake_minimum_required(VERSION 3.22)
project(quadfx VERSION 0.1.0 LANGUAGES C CXX ASM)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(QuadfxCommon)

enable_testing()

# QUADFX_SKIP: areas to leave out of this build tree, e.g. -DQUADFX_SKIP="host_sim;train"
# (areas: codegen host_sim train, and test areas kernels codegen firmware link sim train target).
set(QUADFX_SKIP "" CACHE STRING "Areas to leave out of this build (semicolon list)")

add_subdirectory(kernels)
add_subdirectory(weights)
add_subdirectory(firmware)
if(NOT CMAKE_CROSSCOMPILING)
  foreach(area codegen host_sim)
    if(NOT area IN_LIST QUADFX_SKIP)
      add_subdirectory(${area})
    endif()
  endforeach()
endif()
add_subdirectory(tests)

quadfx_print_summary()
