# quadfx-codegen and the model I/O it shares with the simulator and the trainer (host only).
#   quadfx_modelio      safetensors read/write, model specs, the float reference model (and the
#                       name/comment rules specs use); what quadfx_sim and quadfx-train link
#   quadfx_codegen_lib  quantiser, emitter, report, decision table, examples, driver (+ modelio)
#   quadfx-codegen      the command-line tool (see codegen/README.md)
if(NOT nlohmann_json_FOUND OR NOT CLI11_FOUND)
  quadfx_note_component("codegen" "NOT built" "(needs nlohmann-json3-dev and libcli11-dev)")
  return()
endif()

add_library(quadfx_modelio STATIC
  src/safetensors.cpp
  src/spec.cpp
  src/resolve.cpp
  src/float_model.cpp
  src/emit_util.cpp)
add_library(quadfx::modelio ALIAS quadfx_modelio)
target_include_directories(quadfx_modelio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(quadfx_modelio PUBLIC nlohmann_json::nlohmann_json PRIVATE quadfx_warnings)

add_library(quadfx_codegen_lib STATIC
  src/quantize.cpp
  src/int_runner.cpp
  src/emit.cpp
  src/report.cpp
  src/decision_table.cpp
  src/example.cpp
  src/driver.cpp)
add_library(quadfx::codegen ALIAS quadfx_codegen_lib)
target_include_directories(quadfx_codegen_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(quadfx_codegen_lib PUBLIC quadfx::modelio nlohmann_json::nlohmann_json quadfx::kernels
  PRIVATE quadfx_warnings)

add_executable(quadfx-codegen tools/main.cpp)
target_link_libraries(quadfx-codegen PRIVATE quadfx::codegen CLI11::CLI11 quadfx_warnings)

# quadfx_codegen_generate(<target> SPEC <spec.json> OUT_DIR <dir> [DEPENDS ...])
# Runs quadfx-codegen at build time into OUT_DIR (never into weights/) and defines <target>,
# a custom target producing OUT_DIR/<name>.cpp/.hpp/.report.{md,json}; NAME is the spec's name.
function(quadfx_codegen_generate target)
  cmake_parse_arguments(ARG "" "SPEC;OUT_DIR;NAME" "DEPENDS" ${ARGN})
  set(outs ${ARG_OUT_DIR}/${ARG_NAME}.hpp ${ARG_OUT_DIR}/${ARG_NAME}.cpp
           ${ARG_OUT_DIR}/${ARG_NAME}.report.md ${ARG_OUT_DIR}/${ARG_NAME}.report.json
           ${ARG_OUT_DIR}/${ARG_NAME}.golden.hpp)
  add_custom_command(OUTPUT ${outs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${ARG_OUT_DIR}
    COMMAND quadfx-codegen generate --out-dir ${ARG_OUT_DIR} ${ARG_SPEC}
    DEPENDS quadfx-codegen ${ARG_SPEC} ${ARG_DEPENDS}
    COMMENT "quadfx-codegen ${ARG_NAME}"
    VERBATIM)
  add_custom_target(${target} DEPENDS ${outs})
endfunction()
