# Tests of quadfx-codegen (unit, functional) and of the committed generated models.
if(CMAKE_CROSSCOMPILING)
  # On the board: the committed generated models against their golden vectors (label target).
  include(QuadfxTarget OPTIONAL)
  if(COMMAND quadfx_add_firmware AND TARGET quadfx::hal)
    # + the test models (GRU int16 / int8, 2-layer LSTM) committed under models/generated.
    file(GLOB QUADFX_CODEGEN_TEST_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/models/generated/quadfx/weights/*.cpp)
    quadfx_add_firmware(quadfx-target-generated SOURCES target_generated.cpp ${QUADFX_CODEGEN_TEST_MODEL_SOURCES}
                        LIBS quadfx_example_weights quadfx::weights)
    target_include_directories(quadfx-target-generated PRIVATE ${PROJECT_SOURCE_DIR}/tests/target
                               ${CMAKE_CURRENT_SOURCE_DIR}/models/generated)
    target_compile_definitions(quadfx-target-generated PRIVATE QUADFX_ICOUNT_SHIFT=0)
    quadfx_add_target_test(quadfx-target-generated TEST_NAME target.generated_models TIMEOUT 300 ICOUNT_SHIFT 0)
  endif()
  return()
endif()
if(NOT TARGET quadfx-codegen OR NOT GTest_FOUND)
  quadfx_note_component("codegen tests" "left out" "(needs quadfx-codegen and GoogleTest)")
  return()
endif()
include(GoogleTest)
set(QUADFX_WEIGHTS_DIR ${PROJECT_SOURCE_DIR}/weights)

add_executable(quadfx-test-codegen
  test_safetensors.cpp
  test_spec.cpp
  test_quantize.cpp
  test_qformat.cpp
  test_decision_table.cpp)
target_link_libraries(quadfx-test-codegen PRIVATE quadfx::codegen quadfx::weights GTest::gtest_main quadfx_warnings)
target_compile_definitions(quadfx-test-codegen PRIVATE QUADFX_WEIGHTS_DIR="${QUADFX_WEIGHTS_DIR}")
gtest_discover_tests(quadfx-test-codegen TEST_PREFIX "codegen." PROPERTIES LABELS unit)

# Bad input: runs the real tool on a corpus of malformed files.
add_executable(quadfx-test-codegen-malformed test_malformed.cpp test_malformed_values.cpp)
target_link_libraries(quadfx-test-codegen-malformed PRIVATE quadfx::codegen GTest::gtest_main quadfx_warnings)
target_compile_definitions(quadfx-test-codegen-malformed PRIVATE
  QUADFX_CODEGEN_EXE="$<TARGET_FILE:quadfx-codegen>" QUADFX_WEIGHTS_DIR="${QUADFX_WEIGHTS_DIR}")
add_dependencies(quadfx-test-codegen-malformed quadfx-codegen)
gtest_discover_tests(quadfx-test-codegen-malformed TEST_PREFIX "codegen." PROPERTIES LABELS functional)

# The committed generated models against the golden vectors in their reports, and the test
# models of tests/codegen/models (seeded GRU int16 / int8 and 2-layer LSTM, written by
# `quadfx-codegen example`, generated into models/generated, compiled for host and target).
file(GLOB QUADFX_CODEGEN_TEST_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/models/generated/quadfx/weights/*.cpp)
add_library(quadfx_codegen_test_models STATIC ${QUADFX_CODEGEN_TEST_MODEL_SOURCES})
target_include_directories(quadfx_codegen_test_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/models/generated)
target_link_libraries(quadfx_codegen_test_models PUBLIC quadfx::kernels PRIVATE quadfx_embedded_flags)
add_executable(quadfx-test-generated-models test_generated.cpp)
target_link_libraries(quadfx-test-generated-models PRIVATE quadfx_example_weights quadfx_codegen_test_models nlohmann_json::nlohmann_json
                      GTest::gtest_main)
target_compile_definitions(quadfx-test-generated-models PRIVATE QUADFX_WEIGHTS_DIR="${QUADFX_WEIGHTS_DIR}")
gtest_discover_tests(quadfx-test-generated-models TEST_PREFIX "codegen." PROPERTIES LABELS functional)

# --check for every committed model spec (weights/ and models/ here) and the decision table:
# generated files up to date.
file(GLOB QUADFX_COMMITTED_SPECS CONFIGURE_DEPENDS ${QUADFX_WEIGHTS_DIR}/*.spec.json)
file(GLOB QUADFX_CODEGEN_TEST_SPECS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/models/*.spec.json)
foreach(spec IN LISTS QUADFX_COMMITTED_SPECS QUADFX_CODEGEN_TEST_SPECS)
  get_filename_component(spec_name ${spec} NAME)
  string(REPLACE ".spec.json" "" model ${spec_name})
  add_test(NAME codegen.check.${model} COMMAND quadfx-codegen generate --check ${spec})
  set_tests_properties(codegen.check.${model} PROPERTIES LABELS functional)
endforeach()
if(EXISTS ${QUADFX_WEIGHTS_DIR}/decision_table.json)
  add_test(NAME codegen.check.decision_table COMMAND quadfx-codegen generate --check ${QUADFX_WEIGHTS_DIR}/decision_table.json)
  set_tests_properties(codegen.check.decision_table PROPERTIES LABELS functional)
endif()

if(Torch_FOUND AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/CMakeLists.txt)
  add_subdirectory(e2e)
endif()
add_subdirectory(import)  # rsl_rl checkpoint import (PyTorch in the test; skipped without it)
if(benchmark_FOUND AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()

# libFuzzer targets for the codegen readers and the whole pipeline (tests/fuzz/codegen), built
# with clang outside the main compiler, ASan + UBSan; QUADFX_CLANGXX / QUADFX_CLANG_HAS_LIBFUZZER
# come from tests/link. In ctest each runs QUADFX_CODEGEN_FUZZ_SECONDS from its committed seeds
# (copied into the build folder, which collects the new inputs). Longer campaigns, by hand:
#   build/<preset>/bin/quadfx_codegen_fuzz_<target> -max_total_time=600 -timeout=10 <corpus dir>
# tests/link (processed after this folder) finds clang and probes libFuzzer: the targets are
# defined when the tests folder is complete.
set(QUADFX_CODEGEN_FUZZ_SECONDS 15 CACHE STRING "Seconds per codegen fuzz target in ctest")
function(quadfx_codegen_fuzzers)
  set(_bin ${PROJECT_BINARY_DIR}/tests/codegen)
  if(QUADFX_CLANGXX AND QUADFX_CLANG_HAS_LIBFUZZER AND NOT QUADFX_SANITIZE)
    set(_fz ${PROJECT_SOURCE_DIR}/tests/fuzz/codegen)
    file(GLOB _cg_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/codegen/src/*.cpp)
    file(GLOB _cg_headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/codegen/include/quadfx/codegen/*.hpp
         ${PROJECT_SOURCE_DIR}/kernels/include/quadfx/kernels/*.hpp)
    set(_fz_objs)
    foreach(src IN LISTS _cg_sources)
      get_filename_component(stem ${src} NAME_WE)
      set(obj ${_bin}/fuzz_obj/${stem}.o)
      add_custom_command(OUTPUT ${obj}
        COMMAND ${CMAKE_COMMAND} -E make_directory ${_bin}/fuzz_obj
        COMMAND ${QUADFX_CLANGXX} -std=c++17 -O1 -g -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                -I${PROJECT_SOURCE_DIR}/codegen/include -I${PROJECT_SOURCE_DIR}/kernels/include -c ${src} -o ${obj}
        DEPENDS ${src} ${_cg_headers} VERBATIM)
      list(APPEND _fz_objs ${obj})
    endforeach()
    foreach(t safetensors spec decision_table pipeline)
      set(bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/quadfx_codegen_fuzz_${t})
      add_custom_command(OUTPUT ${bin}
        COMMAND ${QUADFX_CLANGXX} -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
                -I${PROJECT_SOURCE_DIR}/codegen/include -I${PROJECT_SOURCE_DIR}/kernels/include
                ${_fz}/fuzz_${t}.cpp ${_fz_objs} -o ${bin}
        DEPENDS ${_fz}/fuzz_${t}.cpp ${_fz}/fuzz_common.hpp ${_fz_objs} ${_cg_headers}
        COMMENT "libFuzzer target quadfx_codegen_fuzz_${t} (${QUADFX_CLANGXX})" VERBATIM)
      add_custom_target(quadfx_codegen_fuzz_${t} ALL DEPENDS ${bin})
      set(work ${_bin}/fuzz_corpus/${t})
      add_test(NAME codegen.fuzz_${t}
        COMMAND sh -c "mkdir -p '${work}' && cp '${_fz}/corpus/${t}/'* '${work}/' && '${bin}' -seed=1 -max_total_time=${QUADFX_CODEGEN_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=1536 -max_len=4096 -artifact_prefix='${work}/../${t}-' '${work}'")
      set_tests_properties(codegen.fuzz_${t} PROPERTIES LABELS unit TIMEOUT 120)
    endforeach()
    quadfx_note_component("codegen fuzzers" "built" "(${QUADFX_CLANGXX}, ${QUADFX_CODEGEN_FUZZ_SECONDS} s each in ctest)")
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR}/tests CALL quadfx_codegen_fuzzers)
