# Kernel tests (host): golden vectors, Q-format rules, activation error bounds, dense and LSTM
# fixed vs float, LibTorch references (when found), the golden generator and benchmarks.
if(CMAKE_CROSSCOMPILING)
  return()
endif()
if(NOT GTest_FOUND)
  quadfx_note_component("kernel tests" "NOT built" "(GoogleTest not found)")
  return()
endif()
include(GoogleTest)

add_executable(quadfx-test-kernels
  test_golden.cpp test_qformat.cpp test_activations.cpp test_dense.cpp test_lstm.cpp)
target_include_directories(quadfx-test-kernels PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(quadfx-test-kernels PRIVATE quadfx::kernels GTest::gtest_main quadfx_warnings)
gtest_discover_tests(quadfx-test-kernels TEST_PREFIX "kernels." PROPERTIES LABELS unit
  DISCOVERY_TIMEOUT 60)

if(CLI11_FOUND)
  add_executable(quadfx-gen-golden gen_golden.cpp)
  target_link_libraries(quadfx-gen-golden PRIVATE quadfx::kernels CLI11::CLI11)
  # The committed header must be exactly what the generator writes.
  add_test(NAME kernels.golden_vectors_up_to_date
    COMMAND quadfx-gen-golden --check -o ${CMAKE_CURRENT_SOURCE_DIR}/golden_vectors.hpp)
  set_tests_properties(kernels.golden_vectors_up_to_date PROPERTIES LABELS unit)
endif()

if(Torch_FOUND)
  add_executable(quadfx-test-kernels-torch test_torch_reference.cpp)
  target_include_directories(quadfx-test-kernels-torch PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(quadfx-test-kernels-torch PRIVATE quadfx::kernels GTest::gtest_main ${TORCH_LIBRARIES})
  gtest_discover_tests(quadfx-test-kernels-torch TEST_PREFIX "kernels.torch." PROPERTIES LABELS functional
    DISCOVERY_TIMEOUT 120)
else()
  quadfx_note_component("kernel LibTorch reference tests" "NOT built" "(LibTorch not found)")
endif()

if(benchmark_FOUND)
  add_executable(quadfx-bench-kernels bench_kernels.cpp)
  target_include_directories(quadfx-bench-kernels PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(quadfx-bench-kernels PRIVATE quadfx::kernels benchmark::benchmark)
endif()
