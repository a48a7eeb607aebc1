# Shared build settings and optional-component discovery.
include_guard(GLOBAL)

# Eigen is header-only; on cross builds it comes from the host's /usr/include/eigen3.
find_path(QUADFX_EIGEN3_INCLUDE_DIR Eigen/Core
  PATHS /usr/include/eigen3 /usr/local/include/eigen3
  NO_CMAKE_FIND_ROOT_PATH)
if(NOT QUADFX_EIGEN3_INCLUDE_DIR)
  message(FATAL_ERROR "Eigen 3 not found: install libeigen3-dev (scripts/install-deps.sh does)")
endif()
add_library(quadfx_eigen INTERFACE)
target_include_directories(quadfx_eigen SYSTEM INTERFACE ${QUADFX_EIGEN3_INCLUDE_DIR})
# Fixed-size types only: any Eigen heap allocation is an error.
target_compile_definitions(quadfx_eigen INTERFACE EIGEN_NO_MALLOC EIGEN_DONT_VECTORIZE=0)

# Warnings for the project's own code.
add_library(quadfx_warnings INTERFACE)
target_compile_options(quadfx_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion>)

# Flags for code that must run on the board: no exceptions, no RTTI, no heap.
add_library(quadfx_embedded_flags INTERFACE)
target_compile_options(quadfx_embedded_flags INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti -fno-threadsafe-statics>)

# Components left out (or found) are collected and printed once at the end of configure.
set_property(GLOBAL PROPERTY QUADFX_COMPONENTS "")
function(quadfx_note_component name state why)
  set_property(GLOBAL APPEND PROPERTY QUADFX_COMPONENTS "${name}: ${state} ${why}")
endfunction()

function(quadfx_print_summary)
  get_property(items GLOBAL PROPERTY QUADFX_COMPONENTS)
  foreach(item IN LISTS items)
    message(STATUS "quadfx component ${item}")
  endforeach()
endfunction()

if(NOT CMAKE_CROSSCOMPILING)
  find_package(GTest QUIET)
  find_package(benchmark QUIET)
  find_package(nlohmann_json 3 QUIET)
  find_package(CLI11 QUIET)
  find_package(Bullet QUIET)
  # LibTorch (Debian's libtorch-dev) is optional: trainer and reference tests only.
  find_package(Torch QUIET)
  if(Torch_FOUND)
    quadfx_note_component("LibTorch" "found" "(trainer and LibTorch reference tests built)")
  else()
    quadfx_note_component("LibTorch" "NOT found" "(trainer and LibTorch reference tests left out; install libtorch-dev)")
  endif()
  find_program(QUADFX_QEMU qemu-system-arm)
endif()
