# quadfx-sim sweep / report (included by tests/sim/CMakeLists.txt): the sweep through the real
# GNU parallel against the in-process one, and the CI version of the report.
find_program(QUADFX_GNU_PARALLEL parallel)
if(TARGET quadfx-sim AND QUADFX_GNU_PARALLEL)
  add_test(NAME sim.sweep_parallel
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep_parallel.sh $<TARGET_FILE:quadfx-sim>
                   ${CMAKE_CURRENT_BINARY_DIR}/sweep_parallel)
  set_tests_properties(sim.sweep_parallel PROPERTIES LABELS functional TIMEOUT 300)
endif()
if(TARGET quadfx-sim)
  add_test(NAME sim.report_ci
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_report_ci.sh ${PROJECT_SOURCE_DIR}/host_sim/report/regenerate.sh
                   $<TARGET_FILE_DIR:quadfx-sim> ${CMAKE_CURRENT_BINARY_DIR}/report_ci)
  set_tests_properties(sim.report_ci PROPERTIES LABELS functional TIMEOUT 300)
endif()
# The README's headline table (Table 7, both combine modes) is the one the committed rows give.
if(TARGET quadfx-sim AND EXISTS ${PROJECT_SOURCE_DIR}/report/rows.jsonl.gz)
  add_test(NAME sim.report_headline_in_readme
           COMMAND quadfx-sim report ${PROJECT_SOURCE_DIR}/report/rows.jsonl.gz --headline
                   --check ${PROJECT_SOURCE_DIR}/README.md)
  set_tests_properties(sim.report_headline_in_readme PROPERTIES LABELS unit TIMEOUT 60)
endif()
