# Unit tests of the portable firmware core (host build).
if(NOT GTest_FOUND)
  quadfx_note_component("firmware unit tests" "left out" "(GoogleTest not found)")
  return()
endif()
add_executable(quadfx_test_fw_core
  test_kinematics.cpp
  test_gait_contact.cpp
  test_foothold_observation.cpp
  test_reference_policy.cpp
  test_policy_core.cpp
  test_controllers.cpp)
target_link_libraries(quadfx_test_fw_core PRIVATE quadfx::fw_core quadfx::weights GTest::gtest_main quadfx_warnings)
include(GoogleTest)
gtest_discover_tests(quadfx_test_fw_core PROPERTIES LABELS unit)
