# quadfx_add_model(<target> SPECS <spec.json>... [OUT_DIR <dir>])
#
# Runs quadfx-codegen at build time on each model spec (the safetensors and calibration set it
# names, relative to the spec) into OUT_DIR (default: <current binary dir>/<target>) and makes
# <target> a static library of the generated models. A spec named `name` gives
#   #include "quadfx/weights/<name>.hpp"      namespace quadfx::weights::<name> (Model, ...)
#   #include "quadfx/weights/<name>.golden.hpp"  its golden vectors
#   OUT_DIR/<name>.report.md / .json          formats, sizes, the error against float
# so models of the user's and quadfx's shipped ones coexist as long as the names differ.
# The generator is the target quadfx::quadfx-codegen: in quadfx's own tree the tool it builds,
# from a package the installed one (find_package(quadfx COMPONENTS codegen)).
include_guard(GLOBAL)

function(quadfx_add_model target)
  cmake_parse_arguments(ARG "" "OUT_DIR" "SPECS" ${ARGN})
  if(NOT ARG_SPECS)
    message(FATAL_ERROR "quadfx_add_model(${target}): SPECS is empty")
  endif()
  if(NOT TARGET quadfx::quadfx-codegen)
    message(FATAL_ERROR "quadfx_add_model(${target}): no quadfx::quadfx-codegen (find_package(quadfx COMPONENTS codegen))")
  endif()
  if(NOT ARG_OUT_DIR)
    set(ARG_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/${target})
  endif()
  set(sources "")
  foreach(spec IN LISTS ARG_SPECS)
    get_filename_component(spec ${spec} ABSOLUTE)
    get_filename_component(spec_dir ${spec} DIRECTORY)
    file(READ ${spec} json)
    string(JSON name ERROR_VARIABLE err GET "${json}" name)
    if(err)
      message(FATAL_ERROR "quadfx_add_model(${target}): ${spec}: no field 'name' (${err})")
    endif()
    set(inputs ${spec})
    foreach(field weights calibration)
      string(JSON rel ERROR_VARIABLE err GET "${json}" ${field})
      if(NOT err)
        get_filename_component(file ${rel} ABSOLUTE BASE_DIR ${spec_dir})
        list(APPEND inputs ${file})
      endif()
    endforeach()
    set(gen ${ARG_OUT_DIR}/quadfx/weights)
    add_custom_command(
      OUTPUT ${gen}/${name}.hpp ${gen}/${name}.cpp ${gen}/${name}.golden.hpp
             ${ARG_OUT_DIR}/${name}.report.md ${ARG_OUT_DIR}/${name}.report.json
      COMMAND quadfx::quadfx-codegen generate --out-dir ${ARG_OUT_DIR} ${spec}
      DEPENDS ${inputs} quadfx::quadfx-codegen
      COMMENT "quadfx-codegen ${name}"
      VERBATIM)
    list(APPEND sources ${gen}/${name}.cpp)
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${spec})
  endforeach()
  add_library(${target} STATIC ${sources})
  target_include_directories(${target} PUBLIC ${ARG_OUT_DIR})
  target_link_libraries(${target} PUBLIC quadfx::kernels)
endfunction()
