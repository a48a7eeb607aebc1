# Simulator tests: unit (world, friction, metrics) and closedloop (standing, reference gait).
if(NOT TARGET quadfx_sim OR NOT GTest_FOUND)
  return()
endif()
include(GoogleTest)
find_package(Threads REQUIRED)

add_executable(test_sim_unit test_world.cpp test_friction.cpp test_metrics.cpp)
target_include_directories(test_sim_unit PRIVATE ${PROJECT_SOURCE_DIR}/host_sim/src)
target_include_directories(test_sim_unit SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
target_link_libraries(test_sim_unit PRIVATE quadfx_sim ${BULLET_LIBRARIES} GTest::gtest_main Threads::Threads)
gtest_discover_tests(test_sim_unit PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# Own executable: it replaces operator new and Bullet's allocator to count allocations.
add_executable(test_sim_no_alloc test_no_alloc.cpp)
target_include_directories(test_sim_no_alloc SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
target_link_libraries(test_sim_no_alloc PRIVATE quadfx_sim ${BULLET_LIBRARIES} GTest::gtest_main)
gtest_discover_tests(test_sim_no_alloc PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

add_executable(test_sim_closedloop test_standing.cpp test_reference.cpp)
target_link_libraries(test_sim_closedloop PRIVATE quadfx_sim GTest::gtest_main)
gtest_discover_tests(test_sim_closedloop PROPERTIES LABELS closedloop DISCOVERY_TIMEOUT 60)

add_executable(test_sim_cli test_cli.cpp)
target_link_libraries(test_sim_cli PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(test_sim_cli PRIVATE QUADFX_SIM_EXE="$<TARGET_FILE:quadfx-sim>")
add_dependencies(test_sim_cli quadfx-sim)
# quadfx-hil shares the world options (quadfx/sim/cli_options.hpp): the tests compare the two.
if(TARGET quadfx-hil)
  target_compile_definitions(test_sim_cli PRIVATE QUADFX_HIL_EXE="$<TARGET_FILE:quadfx-hil>")
  add_dependencies(test_sim_cli quadfx-hil)
endif()
gtest_discover_tests(test_sim_cli PROPERTIES LABELS functional DISCOVERY_TIMEOUT 60)

add_executable(test_sim_networks test_sim_networks.cpp)
target_link_libraries(test_sim_networks PRIVATE quadfx_sim GTest::gtest_main)
gtest_discover_tests(test_sim_networks PROPERTIES LABELS closedloop DISCOVERY_TIMEOUT 60)

# One loop, two bridges: the in-process bridge against the framed loop, run_episode through it.
add_executable(test_sim_loop test_sim_loop.cpp)
target_link_libraries(test_sim_loop PRIVATE quadfx_sim GTest::gtest_main)
if(TARGET quadfx_hil)
  target_link_libraries(test_sim_loop PRIVATE quadfx_hil)
  target_compile_definitions(test_sim_loop PRIVATE QUADFX_TEST_HAVE_HIL=1)
endif()
gtest_discover_tests(test_sim_loop PROPERTIES LABELS closedloop DISCOVERY_TIMEOUT 60)

# The headline claims of the shipped networks, closed loop through the board's loop.
add_executable(test_sim_claims test_sim_claims.cpp)
target_link_libraries(test_sim_claims PRIVATE quadfx_sim GTest::gtest_main)
gtest_discover_tests(test_sim_claims PROPERTIES LABELS closedloop DISCOVERY_TIMEOUT 60)

# quadfx-sim sweep and report (sweep_tests.cmake).
include(${CMAKE_CURRENT_SOURCE_DIR}/sweep_tests.cmake)

# The tools find their data (weights, report script, plot script) beside the executable: no
# source path is compiled in, so a copied or installed build works.
foreach(_tool quadfx-sim quadfx-train quadfx-codegen)
  if(TARGET ${_tool})
    add_test(NAME sim.no_source_path_in_${_tool}
      COMMAND sh -c "if strings \"$0\" | grep -qF \"$1\"; then echo \"$0 holds the source path $1\"; exit 1; fi"
              $<TARGET_FILE:${_tool}> ${PROJECT_SOURCE_DIR})
    set_tests_properties(sim.no_source_path_in_${_tool} PROPERTIES LABELS unit)
  endif()
endforeach()
