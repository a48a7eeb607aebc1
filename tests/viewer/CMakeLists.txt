# The 3D viewer (viewer/) and its replay files: the writer (C++), the page's JavaScript under
# node's test runner, the page in headless Chromium, and the committed page against its sources.
if(NOT TARGET quadfx-sim OR NOT GTest_FOUND)
  return()
endif()
include(GoogleTest)

add_executable(test_viewer_replay test_replay.cpp)
target_link_libraries(test_viewer_replay PRIVATE quadfx_sim GTest::gtest_main)
gtest_discover_tests(test_viewer_replay PROPERTIES LABELS functional DISCOVERY_TIMEOUT 60)

set(_runs ${CMAKE_CURRENT_BINARY_DIR}/runs)
set(_sim $<TARGET_FILE:quadfx-sim>)
# Two recorded runs for the page: the adaptive controller against the policy at the fixed nominal
# height, trot 0.5 m/s on mu 0.2 (Coulomb) with a high-friction patch.
set(_floor --gait trot --vx 0.5 --freq 2 --mu 0.2 --combine multiply --patch 1.2:1.8:1.0 --seconds 4 --replay)
add_test(NAME viewer.record_runs
  COMMAND sh -c "d=$1; shift; rm -rf \"$d\" && \"$0\" run --controller adaptive --out \"$d/adaptive\" \"$@\" >/dev/null && \"$0\" run --controller policy --com-height 0 --out \"$d/fixed\" \"$@\" >/dev/null"
          ${_sim} ${_runs} ${_floor})
set_tests_properties(viewer.record_runs PROPERTIES FIXTURES_SETUP viewer_runs LABELS functional)

set(_node ${CMAKE_CURRENT_SOURCE_DIR}/run_node_tests.sh)
add_test(NAME viewer.js_unit
  COMMAND ${_node} unit ${CMAKE_CURRENT_SOURCE_DIR}/replay.test.mjs ${CMAKE_CURRENT_SOURCE_DIR}/kinematics.test.mjs)
set_tests_properties(viewer.js_unit PROPERTIES FIXTURES_REQUIRED viewer_runs LABELS unit SKIP_RETURN_CODE 77
  ENVIRONMENT "QUADFX_REPLAY=${_runs}/adaptive/replay.qfxr")

# Alone on the machine: the page's opening time is one of its checks (budget 2 s).
add_test(NAME viewer.browser
  COMMAND ${_node} browser ${CMAKE_CURRENT_SOURCE_DIR}/browser.test.mjs)
set_tests_properties(viewer.browser PROPERTIES FIXTURES_REQUIRED viewer_runs LABELS functional SKIP_RETURN_CODE 77
  RUN_SERIAL TRUE TIMEOUT 120
  ENVIRONMENT "QUADFX_SIM=${_sim};QUADFX_VIEWER_RUNS=${_runs}/adaptive:${_runs}/fixed;QUADFX_VIEWER_OUT=${CMAKE_CURRENT_BINARY_DIR}/browser")

# viewer/dist/viewer.html is generated: it must be what viewer/build.sh makes of the sources.
add_test(NAME viewer.page_fresh COMMAND sh -c "command -v node >/dev/null || { echo 'node is not installed: skipped'; exit 77; }; exec \"$0\" --check" ${PROJECT_SOURCE_DIR}/viewer/build.sh)
set_tests_properties(viewer.page_fresh PROPERTIES LABELS unit SKIP_RETURN_CODE 77)

# quadfx-sim's replay and view options refuse what they cannot do, naming it.
foreach(_case
    "replay_needs_out|run --controller reference --seconds 1 --replay|--replay needs --out DIR"
    "replay_fps_divides|run --controller reference --seconds 1 --replay --replay-fps 30 --out ${CMAKE_CURRENT_BINARY_DIR}/fps30|--replay-fps 30: must divide the control rate 200 Hz"
    "replay_fps_needs_replay|run --controller reference --seconds 1 --replay-fps 25 --out ${CMAKE_CURRENT_BINARY_DIR}/fps25|--replay-fps needs --replay"
    "view_missing|view ${CMAKE_CURRENT_BINARY_DIR}/no-such-run --html ${CMAKE_CURRENT_BINARY_DIR}/x.html|no-such-run: no such run folder or replay file"
    "view_no_replay|view ${CMAKE_CURRENT_SOURCE_DIR} --html ${CMAKE_CURRENT_BINARY_DIR}/x.html|tests/viewer/replay.qfxr: no replay .write one with quadfx-sim run --out DIR --replay."
    "view_labels|view ${_runs}/adaptive ${_runs}/fixed --label one --html ${CMAKE_CURRENT_BINARY_DIR}/x.html|--label: 1 labels for 2 runs")
  string(REPLACE "|" ";" _parts "${_case}")
  list(GET _parts 0 _name)
  list(GET _parts 1 _args)
  list(GET _parts 2 _expect)
  separate_arguments(_args)
  add_test(NAME viewer.cli_${_name} COMMAND sh -c "\"$0\" \"$@\" 2>&1; echo \"exit=$?\"" ${_sim} ${_args})
  set_tests_properties(viewer.cli_${_name} PROPERTIES LABELS functional PASS_REGULAR_EXPRESSION "${_expect}.*exit=2")
endforeach()
set_tests_properties(viewer.cli_view_labels PROPERTIES FIXTURES_REQUIRED viewer_runs)

# A sweep writes one replay per cell (--replays DIR), each one the page can open.
add_test(NAME viewer.sweep_replays
  COMMAND sh -c "d=$1; rm -rf \"$d\" && \"$0\" sweep --gait trot --vx 0.5,0.8 --controller reference --seed 1 --seconds 1 --skip 0.5 --jobs 1 --quiet --out \"$d/rows.jsonl\" --replays \"$d/replays\" && n=$(ls \"$d/replays\" | grep -c '[.]qfxr$') && test \"$n\" -eq 2 && \"$0\" view \"$d\"/replays/*.qfxr --html \"$d/page.html\" 2>\"$d/view.err\" && ! grep . \"$d/view.err\" && echo \"2 replays, page written\""
          ${_sim} ${CMAKE_CURRENT_BINARY_DIR}/sweep)
set_tests_properties(viewer.sweep_replays PROPERTIES LABELS functional PASS_REGULAR_EXPRESSION "2 replays, page written")
