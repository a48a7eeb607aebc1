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

add_executable(quadfx::quadfx-codegen ALIAS quadfx-codegen)
# quadfx_add_model(): generated models as a library, in this tree and for users of the package.
include(QuadfxCodegen)
