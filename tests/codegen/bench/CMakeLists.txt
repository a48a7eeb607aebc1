# quadfx-bench-models: Google Benchmark of generated models on the host (int8 and int16 weights)
# next to the float reference (kern::DenseF / LstmF on the same float weights). The models are
# seeded examples generated at build time into this build folder.
set(BENCH_DIR ${CMAKE_CURRENT_BINARY_DIR}/models)
set(BENCH_GEN ${CMAKE_CURRENT_BINARY_DIR}/generated)
# name | kind | sizes | bits
set(BENCH_MODELS
  "bench_wtw_i8|mlp|70,512,256,128,12|8"
  "bench_wtw_i16|mlp|70,512,256,128,12|16"
  "bench_small_i8|mlp|256,128,64|8"
  "bench_small_i16|mlp|256,128,64|16"
  "bench_lstm_i8|lstm|45,64,0|8"
  "bench_lstm_i16|lstm|45,64,0|16")
set(BENCH_SOURCES)
foreach(entry IN LISTS BENCH_MODELS)
  string(REPLACE "|" ";" f "${entry}")
  list(GET f 0 name)
  list(GET f 1 kind)
  list(GET f 2 sizes)
  list(GET f 3 bits)
  add_custom_command(OUTPUT ${BENCH_GEN}/quadfx/weights/${name}.hpp ${BENCH_GEN}/quadfx/weights/${name}.cpp
                            ${BENCH_GEN}/${name}.report.md ${BENCH_GEN}/${name}.report.json
    COMMAND ${CMAKE_COMMAND} -E make_directory ${BENCH_DIR} ${BENCH_GEN}
    COMMAND quadfx-codegen example --out-dir ${BENCH_DIR} --name ${name} --kind ${kind} --sizes ${sizes} --weight-bits ${bits} --samples 64
    COMMAND quadfx-codegen generate --out-dir ${BENCH_GEN} ${BENCH_DIR}/${name}.spec.json
    DEPENDS quadfx-codegen
    COMMENT "quadfx-codegen ${name}"
    VERBATIM)
  list(APPEND BENCH_SOURCES ${BENCH_GEN}/quadfx/weights/${name}.cpp)
endforeach()
add_executable(quadfx-bench-models bench_models.cpp ${BENCH_SOURCES})
target_include_directories(quadfx-bench-models PRIVATE ${BENCH_GEN})
target_link_libraries(quadfx-bench-models PRIVATE quadfx::codegen quadfx::kernels benchmark::benchmark)
target_compile_definitions(quadfx-bench-models PRIVATE QUADFX_BENCH_MODELS="${BENCH_DIR}")
