# A toy parent project with quadfx as a sub-project: add_subdirectory of a checkout, or
# FetchContent from a local path (-DPARENT_QUADFX_FETCH=ON). quadfx must register none of its
# tests and change none of the parent's settings; the parent links the kernels and the loop.
#   cmake -S examples/subproject -B build/parent -DPARENT_QUADFX_SOURCE=<quadfx checkout>
cmake_minimum_required(VERSION 3.22)
project(quadfx_parent LANGUAGES C CXX)
enable_testing()

set(PARENT_QUADFX_SOURCE "${CMAKE_CURRENT_SOURCE_DIR}/../.." CACHE PATH "quadfx source tree")
option(PARENT_QUADFX_FETCH "Use FetchContent (from PARENT_QUADFX_SOURCE) instead of add_subdirectory" OFF)

# The parent's own settings, which quadfx must leave as they are.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/parent-bin)
set(CMAKE_CXX_FLAGS "${CMAKE_CXX_FLAGS} -DPARENT_FLAG=1")
set(_parent_settings CMAKE_RUNTIME_OUTPUT_DIRECTORY CMAKE_LIBRARY_OUTPUT_DIRECTORY CMAKE_ARCHIVE_OUTPUT_DIRECTORY
    CMAKE_CXX_FLAGS CMAKE_C_FLAGS CMAKE_CXX_STANDARD CMAKE_EXPORT_COMPILE_COMMANDS CMAKE_MODULE_PATH
    CMAKE_COMPILE_WARNING_AS_ERROR BUILD_SHARED_LIBS)
foreach(v IN LISTS _parent_settings)
  set(_before_${v} "${${v}}")
endforeach()
foreach(v CMAKE_CXX_FLAGS CMAKE_C_FLAGS CMAKE_EXE_LINKER_FLAGS CMAKE_BUILD_TYPE)
  set(_before_cache_${v} "$CACHE{${v}}")
endforeach()
get_directory_property(_before_options COMPILE_OPTIONS)
get_directory_property(_before_defs COMPILE_DEFINITIONS)
get_directory_property(_before_includes INCLUDE_DIRECTORIES)

if(PARENT_QUADFX_FETCH)
  include(FetchContent)
  FetchContent_Declare(quadfx SOURCE_DIR ${PARENT_QUADFX_SOURCE})
  FetchContent_MakeAvailable(quadfx)
else()
  add_subdirectory(${PARENT_QUADFX_SOURCE} quadfx)
endif()

foreach(v IN LISTS _parent_settings)
  if(NOT "${_before_${v}}" STREQUAL "${${v}}")
    message(FATAL_ERROR "quadfx as a sub-project changed the parent's ${v}: '${_before_${v}}' -> '${${v}}'")
  endif()
endforeach()
get_directory_property(_after_options COMPILE_OPTIONS)
get_directory_property(_after_defs COMPILE_DEFINITIONS)
get_directory_property(_after_includes INCLUDE_DIRECTORIES)
foreach(p options defs includes)
  if(NOT "${_before_${p}}" STREQUAL "${_after_${p}}")
    message(FATAL_ERROR "quadfx as a sub-project changed the parent's directory ${p}")
  endif()
endforeach()
foreach(v CMAKE_CXX_FLAGS CMAKE_C_FLAGS CMAKE_EXE_LINKER_FLAGS CMAKE_BUILD_TYPE)
  if(NOT "${_before_cache_${v}}" STREQUAL "$CACHE{${v}}")
    message(FATAL_ERROR "quadfx as a sub-project changed the cached ${v}")
  endif()
endforeach()
# quadfx's programs follow the parent's output folder (quadfx sets none of its own).
if(TARGET quadfx-codegen)
  get_target_property(_out quadfx-codegen RUNTIME_OUTPUT_DIRECTORY)
  if(NOT "${_out}" STREQUAL "${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
    message(FATAL_ERROR "quadfx as a sub-project put quadfx-codegen in ${_out}, not the parent's ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  endif()
endif()
foreach(t quadfx::kernels quadfx::fw_core quadfx::app quadfx::hal quadfx::weights)
  if(NOT TARGET ${t})
    message(FATAL_ERROR "quadfx as a sub-project defines no ${t}")
  endif()
endforeach()

# The parent's program on quadfx's loop and kernels, and its only test.
add_executable(parent-app parent.cpp)
target_link_libraries(parent-app PRIVATE quadfx::app quadfx::hal quadfx::kernels)
add_test(NAME parent.app COMMAND parent-app)
