# Link protocol and control-loop app tests. Host: unit tests (GoogleTest), the bounded fuzz
# run, and host-in-the-loop runs. Cross builds: the on-board link test in QEMU (label target).
if(CMAKE_CROSSCOMPILING)
  include(QuadfxTarget)
  if(COMMAND quadfx_add_firmware AND TARGET quadfx::app)
    quadfx_add_firmware(quadfx-target-link SOURCES target_link.cpp LIBS quadfx::app)
    target_include_directories(quadfx-target-link PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
      ${PROJECT_SOURCE_DIR}/tests/target)
    quadfx_add_target_test(quadfx-target-link TEST_NAME target.link TIMEOUT 120)
    # Profiling build: per-stage instruction counts of a policy tick (prints figures).
    quadfx_add_firmware(quadfx-profile SOURCES target_profile.cpp LIBS quadfx::app quadfx::weights)
    target_include_directories(quadfx-profile PRIVATE ${PROJECT_SOURCE_DIR}/tests/target)
    # The per-layer breakdown keeps seeded copies of every layer in RAM (about 260 KB): only on
    # boards with that much (the stm32f405 has 128 KiB; the same core runs it on mps2-an386).
    if(DEFINED QUADFX_BOARD_RAM_BYTES AND QUADFX_BOARD_RAM_BYTES LESS 1048576)
      target_compile_definitions(quadfx-profile PRIVATE QUADFX_PROFILE_BREAKDOWN=0)
    else()
      target_compile_definitions(quadfx-profile PRIVATE QUADFX_PROFILE_BREAKDOWN=1)
    endif()
    quadfx_add_target_test(quadfx-profile TEST_NAME target.profile_stages ICOUNT_SHIFT 2 TIMEOUT 300)
  endif()
  return()
endif()

if(NOT GTest_FOUND)
  quadfx_note_component("link tests" "NOT built" "(GoogleTest not found)")
  return()
endif()
include(GoogleTest)

add_executable(quadfx_link_tests test_link_protocol.cpp test_cobs_crc.cpp test_wire_bytes.cpp)
target_link_libraries(quadfx_link_tests PRIVATE quadfx::link quadfx::fw_core GTest::gtest_main quadfx_warnings)
gtest_discover_tests(quadfx_link_tests PROPERTIES LABELS unit)

# Fuzz target for the frame decoder: libFuzzer with clang (Debian's clang + libclang-rt-dev),
# built outside the main compiler so a gcc build can still run it. A bounded, seeded run
# (QUADFX_FUZZ_RUNS inputs) is a unit test; run the binary by hand for longer campaigns:
#   build/<preset>/bin/quadfx_link_fuzz -max_total_time=600 <corpus dir>
find_program(QUADFX_CLANGXX NAMES clang++-14 clang++)
set(QUADFX_FUZZ_RUNS 200000 CACHE STRING "Inputs per bounded fuzz run in ctest")
if(QUADFX_CLANGXX AND NOT DEFINED QUADFX_CLANG_HAS_LIBFUZZER)
  # clang without its runtime (libclang-rt-dev) cannot link -fsanitize=fuzzer: check once.
  set(_probe_dir ${CMAKE_CURRENT_BINARY_DIR}/fuzz_probe)
  file(MAKE_DIRECTORY ${_probe_dir})
  file(WRITE ${_probe_dir}/probe.cpp
    "#include <cstddef>\n#include <cstdint>\nextern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }\n")
  execute_process(COMMAND ${QUADFX_CLANGXX} -fsanitize=fuzzer,address,undefined ${_probe_dir}/probe.cpp -o ${_probe_dir}/probe
    RESULT_VARIABLE _probe_rc OUTPUT_QUIET ERROR_QUIET)
  if(_probe_rc EQUAL 0)
    set(QUADFX_CLANG_HAS_LIBFUZZER ON CACHE INTERNAL "clang links -fsanitize=fuzzer")
  else()
    set(QUADFX_CLANG_HAS_LIBFUZZER OFF CACHE INTERNAL "clang links -fsanitize=fuzzer")
  endif()
endif()
if(QUADFX_CLANGXX AND QUADFX_CLANG_HAS_LIBFUZZER AND NOT QUADFX_SANITIZE)
  set(_fuzz_bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/quadfx_link_fuzz)
  set(_link_src ${PROJECT_SOURCE_DIR}/firmware/link)
  add_custom_command(OUTPUT ${_fuzz_bin}
    COMMAND ${QUADFX_CLANGXX} -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined
            -fno-sanitize-recover=undefined
            -I${_link_src}/include -I${PROJECT_SOURCE_DIR}/firmware/core/include
            -I${PROJECT_SOURCE_DIR}/firmware/app/include
            ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_frame_decoder.cpp
            ${_link_src}/src/cobs.cpp ${_link_src}/src/protocol.cpp -o ${_fuzz_bin}
    DEPENDS fuzz_frame_decoder.cpp ${_link_src}/src/cobs.cpp ${_link_src}/src/protocol.cpp
            ${_link_src}/include/quadfx/link/protocol.hpp ${_link_src}/include/quadfx/link/cobs.hpp
            ${_link_src}/include/quadfx/link/crc32.hpp ${_link_src}/include/quadfx/link/words.hpp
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

  # Fuzz target for the control loop and the supervisor: scripted CRC-valid frames, the
  # actuation limits asserted after every period (fuzz_control_loop.cpp). Bounded in ctest
  # by time (QUADFX_LOOP_FUZZ_SECONDS); by hand, e.g. 10 M inputs:
  #   build/<preset>/bin/quadfx_loop_fuzz -seed=1 -runs=10000000 -max_len=512 <corpus dir>
  set(QUADFX_LOOP_FUZZ_SECONDS 20 CACHE STRING "Seconds of the bounded control-loop fuzz run in ctest")
  set(_loop_fuzz_bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/quadfx_loop_fuzz)
  set(_app_src ${PROJECT_SOURCE_DIR}/firmware/app)
  set(_core_src ${PROJECT_SOURCE_DIR}/firmware/core)
  set(_loop_fuzz_sources ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_control_loop.cpp ${_app_src}/src/safety.cpp
      ${_app_src}/src/failsafe_ladder.cpp ${_app_src}/src/frame_intake.cpp
      ${_app_src}/src/control_loop.cpp ${_link_src}/src/cobs.cpp ${_link_src}/src/protocol.cpp ${_core_src}/src/robot.cpp)
  file(GLOB _loop_fuzz_headers ${_app_src}/include/quadfx/app/*.hpp ${_link_src}/include/quadfx/link/*.hpp
       ${_core_src}/include/quadfx/fw/pd.hpp ${_core_src}/include/quadfx/fw/command_limits.hpp
       ${_core_src}/include/quadfx/fw/types.hpp ${_core_src}/include/quadfx/fw/robot.hpp)
  add_custom_command(OUTPUT ${_loop_fuzz_bin}
    COMMAND ${QUADFX_CLANGXX} -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined
            -fno-sanitize-recover=undefined
            -I${_app_src}/include -I${_link_src}/include -I${_core_src}/include
            ${_loop_fuzz_sources} -o ${_loop_fuzz_bin}
    DEPENDS ${_loop_fuzz_sources} ${_loop_fuzz_headers}
    COMMENT "libFuzzer target quadfx_loop_fuzz (${QUADFX_CLANGXX})" VERBATIM)
  add_custom_target(quadfx_loop_fuzz ALL DEPENDS ${_loop_fuzz_bin})
  set(_loop_corpus ${CMAKE_CURRENT_BINARY_DIR}/loop_fuzz_corpus)
  add_test(NAME link.fuzz_control_loop
    COMMAND sh -c "mkdir -p '${_loop_corpus}' && '${_loop_fuzz_bin}' -seed=1 -max_total_time=${QUADFX_LOOP_FUZZ_SECONDS} -max_len=512 '${_loop_corpus}'")
  set_tests_properties(link.fuzz_control_loop PROPERTIES LABELS unit TIMEOUT 300)
  # Inputs the long campaigns stopped on, replayed (each must run clean).
  file(GLOB _loop_fuzz_regressions ${CMAKE_CURRENT_SOURCE_DIR}/loop_fuzz_regressions/*)
  add_test(NAME link.fuzz_control_loop_regressions COMMAND ${_loop_fuzz_bin} ${_loop_fuzz_regressions})
  set_tests_properties(link.fuzz_control_loop_regressions PROPERTIES LABELS unit TIMEOUT 60)
else()
  quadfx_note_component("link fuzzer" "NOT built" "(needs clang++ with libFuzzer: clang-14 libclang-rt-14-dev; off under sanitizer presets)")
endif()

add_executable(quadfx_app_tests test_control_loop.cpp test_control_loop_frames.cpp test_supervisor_checks.cpp test_supervisor_limits.cpp test_loop_parts.cpp)
target_link_libraries(quadfx_app_tests PRIVATE quadfx::app GTest::gtest_main quadfx_warnings)
gtest_discover_tests(quadfx_app_tests PROPERTIES LABELS unit)

# Bad option values: refused with exit status 2 and a message naming the option (the regex
# matches the message and the status the shell appends).
function(quadfx_expect_refused name regex)
  add_test(NAME ${name} COMMAND sh -c "\"$0\" \"$@\" >/dev/null; echo exit=$?" ${ARGN})
  set_tests_properties(${name} PROPERTIES LABELS unit TIMEOUT 60 PASS_REGULAR_EXPRESSION "${regex}.*exit=2")
endfunction()
if(TARGET quadfx-sim)
  set(_sim $<TARGET_FILE:quadfx-sim> run --controller stand --seconds 1)
  quadfx_expect_refused(cli.sim_refuses_mu_inf "--mu inf: not a finite number" ${_sim} --mu inf)
  quadfx_expect_refused(cli.sim_refuses_patch_inf "--patch 0:inf:0.5: X1 inf: not a finite number" ${_sim} --patch 0:inf:0.5)
  quadfx_expect_refused(cli.sim_refuses_joint_noise_nan "--joint-noise nan: not a finite number" ${_sim} --joint-noise nan)
  quadfx_expect_refused(cli.sim_refuses_skip_beyond_seconds "--skip 5: must be shorter than --seconds 1" ${_sim} --skip 5)
  quadfx_expect_refused(cli.sim_refuses_duty_beyond_table "--duty 0.95: duty must be in 0.2 .. 0.8" ${_sim} --duty 0.95)
endif()
if(TARGET quadfx-hil)
  set(_hil_host $<TARGET_FILE:quadfx-hil> --board host --controller reference --seconds 2)
  quadfx_expect_refused(cli.hil_refuses_nan_burst_nan "--nan-burst 1:nan: D nan: not a finite number" ${_hil_host} --nan-burst 1:nan)
  quadfx_expect_refused(cli.hil_refuses_drop_beyond_1 "--drop 1.5: a probability must be in 0 .. 1" ${_hil_host} --drop 1.5)
  quadfx_expect_refused(cli.hil_refuses_a_non_elf_firmware "is not an ELF file"
    $<TARGET_FILE:quadfx-hil> --board mps2-an386 --firmware ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt --seconds 1)
  quadfx_expect_refused(cli.hil_refuses_a_host_binary_as_firmware "is not a 32-bit little-endian ARM ELF"
    $<TARGET_FILE:quadfx-hil> --board mps2-an386 --firmware $<TARGET_FILE:quadfx-hil> --seconds 1)
  # An M4 image on the M7 board (skipped until the cortex-m4 preset has built it).
  quadfx_expect_refused(cli.hil_refuses_an_image_for_another_board "was built for mps2-an386, not for --board mps2-an500"
    $<TARGET_FILE:quadfx-hil> --board mps2-an500 --controller reference
    --firmware ${PROJECT_SOURCE_DIR}/build/cortex-m4/bin/quadfx-fw-reference.elf --seconds 1)
  set_tests_properties(cli.hil_refuses_an_image_for_another_board PROPERTIES SKIP_REGULAR_EXPRESSION "not found")
endif()

# Host-in-the-loop runs (quadfx-hil). The host board needs no emulator; the QEMU boards use the
# firmware ELFs of the cortex-m4 / cortex-m7 presets (build/cortex-m*/bin) and are skipped
# (exit 77) until those exist: scripts/test.sh builds every preset before running tests.
if(TARGET quadfx-hil)
  set(_hil $<TARGET_FILE:quadfx-hil>)
  set(_faults --drop 0.1 --corrupt 0.01 --delay 0.02 --nan-burst 2:0.05)
  add_test(NAME hil.host.trot_faults
    COMMAND ${_hil} --board host --controller reference --vx 1.0 --seconds 5 ${_faults}
            --require-upright --require-recovery)
  set_tests_properties(hil.host.trot_faults PROPERTIES LABELS closedloop TIMEOUT 120)
  # Blackouts on held-out fault phases (firmware/app/README.md, "Failsafe ladder"): the adaptive
  # controller upright and back in Run through sensor blackouts of 0.2 s and 0.5 s starting at
  # 8 + 0.13 k s, on the host loop (the boards give the same runs), for fault seeds k = 11 - 20
  # (the ladder's defaults were screened on k = 1 - 10: docs/decisions/failsafe-time-constants.md).
  # Held-out spread, k = 11 - 30: 0.2 s upright in 20 of 20, 0.5 s in 18 of 20 (k = 16, 26 fall).
  # Bounds: one run of margin below what k = 11 - 20 gives (10 and 9 of 10). Re-measure:
  #   tests/link/test_blackout_heldout.sh build/host/bin/quadfx-hil 0.5 11 20 0   (and 0.2)
  set(QUADFX_BLACKOUT_FIRST_SEED 11)
  set(QUADFX_BLACKOUT_SEEDS 10)
  set(QUADFX_BLACKOUT_MIN_UPRIGHT_0.2 9)
  set(QUADFX_BLACKOUT_MIN_UPRIGHT_0.5 8)
  foreach(dur 0.2 0.5)
    add_test(NAME hil.host.adaptive_blackout_${dur}s_heldout
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_blackout_heldout.sh ${_hil} ${dur} ${QUADFX_BLACKOUT_FIRST_SEED}
              ${QUADFX_BLACKOUT_SEEDS} ${QUADFX_BLACKOUT_MIN_UPRIGHT_${dur}})
    set_tests_properties(hil.host.adaptive_blackout_${dur}s_heldout PROPERTIES LABELS closedloop TIMEOUT 300)
  endforeach()
  set(QUADFX_HIL_FW_DIR_M4 ${PROJECT_SOURCE_DIR}/build/cortex-m4/bin CACHE PATH
      "Where the HIL tests find quadfx-fw*.elf for mps2-an386 (the cortex-m4 preset's bin)")
  set(QUADFX_HIL_FW_DIR_M7 ${PROJECT_SOURCE_DIR}/build/cortex-m7/bin CACHE PATH
      "Where the HIL tests find quadfx-fw*.elf for mps2-an500 (the cortex-m7 preset's bin)")
  set(QUADFX_HIL_FW_DIR_STM32 ${PROJECT_SOURCE_DIR}/build/cortex-m4-stm32/bin CACHE PATH
      "Where the HIL tests find quadfx-fw*.elf for netduinoplus2 (the cortex-m4-stm32 preset's bin)")
  if(QUADFX_QEMU)
    foreach(board mps2-an386 mps2-an500 netduinoplus2)
      if(board STREQUAL "mps2-an386")
        set(_dir ${QUADFX_HIL_FW_DIR_M4})
      elseif(board STREQUAL "netduinoplus2")
        set(_dir ${QUADFX_HIL_FW_DIR_STM32})
      else()
        set(_dir ${QUADFX_HIL_FW_DIR_M7})
      endif()
      add_test(NAME hil.${board}.trot_faults
        COMMAND ${_hil} --board ${board} --controller reference --firmware ${_dir}/quadfx-fw-reference.elf
                --vx 1.0 --seconds 3 ${_faults} --require-upright --require-recovery --skip-missing-firmware)
      add_test(NAME hil.${board}.networks_bit_identical
        COMMAND ${_hil} --board ${board} --controller adaptive --firmware ${_dir}/quadfx-fw.elf
                --vx 1.0 --seconds 1 --keep-going --require-bit-identical --skip-missing-firmware)
      set_tests_properties(hil.${board}.trot_faults hil.${board}.networks_bit_identical PROPERTIES
        LABELS target TIMEOUT 600 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
    endforeach()
    # The shipped networks bound at 1.5 m/s and 4 Hz on the board, bit-identical to the host.
    add_test(NAME hil.mps2-an386.bound_1.5
      COMMAND ${_hil} --board mps2-an386 --controller adaptive --firmware ${QUADFX_HIL_FW_DIR_M4}/quadfx-fw.elf
              --gait bound --vx 1.5 --freq 4 --seconds 5 --require-upright --require-bit-identical
              --skip-missing-firmware)
    set_tests_properties(hil.mps2-an386.bound_1.5 PROPERTIES
      LABELS target TIMEOUT 600 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
  endif()
endif()
