# Tests of quadfx-codegen (unit, functional) and of the committed generated models.
if(CMAKE_CROSSCOMPILING)
  # On the board: the committed generated models against their golden vectors (label target).
  include(QuadfxTarget OPTIONAL)
  if(COMMAND quadfx_add_firmware AND TARGET quadfx::hal)
    quadfx_add_firmware(quadfx-target-generated SOURCES target_generated.cpp LIBS quadfx::weights)
    target_include_directories(quadfx-target-generated PRIVATE ${PROJECT_SOURCE_DIR}/tests/target)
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
  test_decision_table.cpp)
target_link_libraries(quadfx-test-codegen PRIVATE quadfx::codegen quadfx::weights GTest::gtest_main quadfx_warnings)
target_compile_definitions(quadfx-test-codegen PRIVATE QUADFX_WEIGHTS_DIR="${QUADFX_WEIGHTS_DIR}")
gtest_discover_tests(quadfx-test-codegen TEST_PREFIX "codegen." PROPERTIES LABELS unit)

# Bad input: runs the real tool on a corpus of malformed files.
add_executable(quadfx-test-codegen-malformed test_malformed.cpp)
target_link_libraries(quadfx-test-codegen-malformed PRIVATE quadfx::codegen GTest::gtest_main quadfx_warnings)
target_compile_definitions(quadfx-test-codegen-malformed PRIVATE
  QUADFX_CODEGEN_EXE="$<TARGET_FILE:quadfx-codegen>" QUADFX_WEIGHTS_DIR="${QUADFX_WEIGHTS_DIR}")
add_dependencies(quadfx-test-codegen-malformed quadfx-codegen)
gtest_discover_tests(quadfx-test-codegen-malformed TEST_PREFIX "codegen." PROPERTIES LABELS functional)

# The committed generated models against the golden vectors in their reports.
add_executable(quadfx-test-generated-models test_generated.cpp)
target_link_libraries(quadfx-test-generated-models PRIVATE quadfx::weights nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(quadfx-test-generated-models PRIVATE QUADFX_WEIGHTS_DIR="${QUADFX_WEIGHTS_DIR}")
gtest_discover_tests(quadfx-test-generated-models TEST_PREFIX "codegen." PROPERTIES LABELS functional)

# --check for every committed model spec and the decision table: generated files up to date.
file(GLOB QUADFX_COMMITTED_SPECS CONFIGURE_DEPENDS ${QUADFX_WEIGHTS_DIR}/*.spec.json)
foreach(spec IN LISTS QUADFX_COMMITTED_SPECS)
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
if(benchmark_FOUND AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
