# codegen/import/rsl_rl_import.py end to end: PyTorch writes rsl_rl / legged_gym checkpoints in
# the test, the importer and quadfx-codegen turn them into C++, the host compiler builds it, and
# the outputs are compared with PyTorch's actor on held-out observations. 12 s of CPU; 247 s wall
# measured under nice -n 10 with both cores busy with other jobs (load 5-6): TIMEOUT 600.
# Debian's python3-torch is installed for /usr/bin/python3, which is preferred over a python3 on
# PATH (QUADFX_TORCH_PYTHON overrides). Without PyTorch the test exits 77: ctest reports it skipped.
find_program(QUADFX_TORCH_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(QUADFX_TORCH_PYTHON NAMES python3)
if(NOT QUADFX_TORCH_PYTHON)
  quadfx_note_component("codegen rsl_rl import test" "left out" "(no python3)")
  return()
endif()
add_test(NAME codegen.import_rsl_rl
  COMMAND ${QUADFX_TORCH_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_rsl_rl_import.py
          --importer ${PROJECT_SOURCE_DIR}/codegen/import/rsl_rl_import.py
          --codegen $<TARGET_FILE:quadfx-codegen>
          --cxx ${CMAKE_CXX_COMPILER}
          --include ${PROJECT_SOURCE_DIR}/kernels/include
          --work ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(codegen.import_rsl_rl PROPERTIES LABELS functional SKIP_RETURN_CODE 77 TIMEOUT 600)
