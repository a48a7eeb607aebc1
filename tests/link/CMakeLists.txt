# Link protocol and control-loop app tests (host): unit label.
if(NOT GTest_FOUND)
  quadfx_note_component("link tests" "NOT built" "(GoogleTest not found)")
  return()
endif()
include(GoogleTest)

add_executable(quadfx_link_tests test_link_protocol.cpp)
target_link_libraries(quadfx_link_tests PRIVATE quadfx::link GTest::gtest_main quadfx_warnings)
gtest_discover_tests(quadfx_link_tests PROPERTIES LABELS unit)

# Fuzz target for the frame decoder: libFuzzer with clang (Debian's clang + libclang-rt-dev),
# built outside the main compiler so a gcc build can still run it. A bounded, seeded run
# (QUADFX_FUZZ_RUNS inputs) is a unit test; run the binary by hand for longer campaigns:
#   build/<preset>/bin/quadfx_link_fuzz -max_total_time=600 <corpus dir>
find_program(QUADFX_CLANGXX NAMES clang++-14 clang++)
set(QUADFX_FUZZ_RUNS 200000 CACHE STRING "Inputs per bounded fuzz run in ctest")
if(QUADFX_CLANGXX AND NOT QUADFX_SANITIZE)
  set(_fuzz_bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/quadfx_link_fuzz)
  set(_link_src ${PROJECT_SOURCE_DIR}/firmware/link)
  add_custom_command(OUTPUT ${_fuzz_bin}
    COMMAND ${QUADFX_CLANGXX} -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined
            -fno-sanitize-recover=undefined
            -I${_link_src}/include -I${PROJECT_SOURCE_DIR}/firmware/core/include
            ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_frame_decoder.cpp
            ${_link_src}/src/cobs.cpp ${_link_src}/src/protocol.cpp -o ${_fuzz_bin}
    DEPENDS fuzz_frame_decoder.cpp ${_link_src}/src/cobs.cpp ${_link_src}/src/protocol.cpp
            ${_link_src}/include/quadfx/link/protocol.hpp ${_link_src}/include/quadfx/link/cobs.hpp
            ${_link_src}/include/quadfx/link/crc32.hpp
    COMMENT "libFuzzer target quadfx_link_fuzz (${QUADFX_CLANGXX})" VERBATIM)
  add_custom_target(quadfx_link_fuzz ALL DEPENDS ${_fuzz_bin})

  add_executable(quadfx_link_fuzz_corpus make_fuzz_corpus.cpp)
  target_link_libraries(quadfx_link_fuzz_corpus PRIVATE quadfx::link)
  set(_corpus ${CMAKE_CURRENT_BINARY_DIR}/fuzz_corpus)
  add_test(NAME link.fuzz_decoder
    COMMAND ${CMAKE_COMMAND} -E env
            sh -c "mkdir -p '${_corpus}' && '$<TARGET_FILE:quadfx_link_fuzz_corpus>' '${_corpus}' && '${_fuzz_bin}' -seed=1 -runs=${QUADFX_FUZZ_RUNS} -max_len=1024 '${_corpus}'")
  set_tests_properties(link.fuzz_decoder PROPERTIES LABELS unit)
  quadfx_note_component("link fuzzer" "built" "(${QUADFX_CLANGXX}, ${QUADFX_FUZZ_RUNS} runs in ctest)")
else()
  quadfx_note_component("link fuzzer" "NOT built" "(needs clang++ with libFuzzer: clang-14 libclang-rt-14-dev; off under sanitizer presets)")
endif()

add_executable(quadfx_app_tests test_control_loop.cpp)
target_link_libraries(quadfx_app_tests PRIVATE quadfx::app GTest::gtest_main quadfx_warnings)
gtest_discover_tests(quadfx_app_tests PROPERTIES LABELS unit)
