# Shared build settings and optional-component discovery.
include_guard(GLOBAL)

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

# Eigen is header-only; on cross builds it comes from the host's /usr/include/eigen3.
find_path(QUADFX_EIGEN3_INCLUDE_DIR Eigen/Core
  PATHS /usr/include/eigen3 /usr/local/include/eigen3
  NO_CMAKE_FIND_ROOT_PATH)
if(QUADFX_EIGEN3_INCLUDE_DIR)
  # Exported as quadfx::eigen; the package config (cmake/quadfxConfig.cmake.in) finds the include folder again on the user's
  # machine (the path is not written into the package).
  add_library(quadfx_eigen INTERFACE)
  target_include_directories(quadfx_eigen SYSTEM INTERFACE $<BUILD_INTERFACE:${QUADFX_EIGEN3_INCLUDE_DIR}>)
  # Fixed-size types only: any Eigen heap allocation is an error.
  target_compile_definitions(quadfx_eigen INTERFACE EIGEN_NO_MALLOC EIGEN_DONT_VECTORIZE=0)
  set_target_properties(quadfx_eigen PROPERTIES EXPORT_NAME eigen)
elseif(PROJECT_IS_TOP_LEVEL)
  message(FATAL_ERROR "Eigen 3 not found: install libeigen3-dev (scripts/install-deps.sh does)")
else()
  # As a sub-project the kernels and the code generator need no Eigen: only the firmware parts go.
  quadfx_note_component("firmware core, loop and weights" "NOT built" "(Eigen 3 not found: install libeigen3-dev)")
endif()

# Warnings for the project's own code (exported only because static libraries carry their
# private links: it adds no flags to a user's code).
add_library(quadfx_warnings INTERFACE)
set_target_properties(quadfx_warnings PROPERTIES EXPORT_NAME warnings)
target_compile_options(quadfx_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion>)

# Flags for code that must run on the board: no exceptions, no RTTI, no heap.
add_library(quadfx_embedded_flags INTERFACE)
add_library(quadfx::embedded_flags ALIAS quadfx_embedded_flags)
set_target_properties(quadfx_embedded_flags PROPERTIES EXPORT_NAME embedded_flags)
target_compile_options(quadfx_embedded_flags INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti -fno-threadsafe-statics>)


# Optional host dependencies, each looked for only when a part that uses it is built.
if(NOT CMAKE_CROSSCOMPILING)
  find_package(nlohmann_json 3 QUIET)
  find_package(CLI11 QUIET)
  if(QUADFX_BUILD_TESTS)
    find_package(GTest QUIET)
    find_package(benchmark QUIET)
  endif()
  if(QUADFX_BUILD_SIM)
    find_package(Bullet QUIET)
  endif()
  if(QUADFX_BUILD_SIM OR QUADFX_BUILD_TESTS)
    # LibTorch (Debian's libtorch-dev) is optional: trainer and reference tests only.
    find_package(Torch QUIET)
    if(Torch_FOUND)
      quadfx_note_component("LibTorch" "found" "(trainer and LibTorch reference tests built)")
    else()
      quadfx_note_component("LibTorch" "NOT found" "(trainer and LibTorch reference tests left out; install libtorch-dev)")
    endif()
  endif()
  find_program(QUADFX_QEMU qemu-system-arm)
endif()
