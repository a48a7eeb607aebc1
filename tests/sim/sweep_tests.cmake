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
# The README's headline table (Table 7, both combine modes) against the current code: a few of
# its lines regenerated from their cells (headline_grid.json) must stand in the README verbatim.
if(TARGET quadfx-sim)
  add_test(NAME sim.report_headline_in_readme
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_headline_fresh.sh $<TARGET_FILE:quadfx-sim>
                   ${CMAKE_CURRENT_SOURCE_DIR}/headline_grid.json ${PROJECT_SOURCE_DIR}/README.md
                   ${CMAKE_CURRENT_BINARY_DIR}/headline_fresh)
  set_tests_properties(sim.report_headline_in_readme PROPERTIES LABELS closedloop TIMEOUT 300)
endif()
