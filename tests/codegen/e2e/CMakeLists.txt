# End to end with LibTorch: export (build time) -> quadfx-codegen (build time, into this build
# folder, never into weights/) -> compile the generated code into a test.
set(E2E_DIR ${CMAKE_CURRENT_BINARY_DIR}/models)
set(E2E_GEN ${CMAKE_CURRENT_BINARY_DIR}/generated)

add_executable(quadfx-e2e-export export_torch.cpp)
target_link_libraries(quadfx-e2e-export PRIVATE quadfx::codegen ${TORCH_LIBRARIES})

set(E2E_MODELS e2e_mlp_i8 e2e_mlp_i16 e2e_lstm_i16 e2e_lstm_i8 e2e_lstm2_i16 e2e_lstm2_i8 e2e_gru_i16 e2e_gru_i8 e2e_gru2_i16 e2e_gru2_i8 e2e_nobias_i16 e2e_nobias_i8
               e2e_policy_bf16_i16 e2e_policy_bf16_i8
               e2e_fgb_i16 e2e_head_bias_i16 e2e_tanh_lin_i16 e2e_tiny_row_i16 e2e_lstm2_default_i16)
set(E2E_EXPORTS ${E2E_DIR}/e2e_gru.gates.safetensors ${E2E_DIR}/e2e_gru2.gates.safetensors)
foreach(m IN LISTS E2E_MODELS)
  list(APPEND E2E_EXPORTS ${E2E_DIR}/${m}.spec.json)
endforeach()
add_custom_command(OUTPUT ${E2E_EXPORTS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${E2E_DIR}
  COMMAND quadfx-e2e-export ${E2E_DIR} ${PROJECT_SOURCE_DIR}/weights/policy.safetensors
  DEPENDS quadfx-e2e-export ${PROJECT_SOURCE_DIR}/weights/policy.safetensors
  COMMENT "LibTorch: exporting the end-to-end networks"
  VERBATIM)

set(E2E_SOURCES)
foreach(m IN LISTS E2E_MODELS)
  add_custom_command(OUTPUT ${E2E_GEN}/quadfx/weights/${m}.hpp ${E2E_GEN}/quadfx/weights/${m}.cpp
                            ${E2E_GEN}/${m}.report.md ${E2E_GEN}/${m}.report.json
    COMMAND ${CMAKE_COMMAND} -E make_directory ${E2E_GEN}
    COMMAND quadfx-codegen generate --out-dir ${E2E_GEN} ${E2E_DIR}/${m}.spec.json
    DEPENDS quadfx-codegen ${E2E_DIR}/${m}.spec.json
    COMMENT "quadfx-codegen ${m}"
    VERBATIM)
  list(APPEND E2E_SOURCES ${E2E_GEN}/quadfx/weights/${m}.cpp)
endforeach()

add_executable(quadfx-test-codegen-e2e test_e2e.cpp ${E2E_SOURCES})
target_include_directories(quadfx-test-codegen-e2e PRIVATE ${E2E_GEN})
target_link_libraries(quadfx-test-codegen-e2e PRIVATE quadfx::codegen quadfx::kernels GTest::gtest_main)
target_compile_definitions(quadfx-test-codegen-e2e PRIVATE QUADFX_E2E_DIR="${E2E_DIR}" QUADFX_E2E_GENERATED="${E2E_GEN}")
gtest_discover_tests(quadfx-test-codegen-e2e TEST_PREFIX "codegen." PROPERTIES LABELS functional)

