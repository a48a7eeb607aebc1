# Trainer tests: PPO core on a toy task, then the locomotion env, reward and export smoke test.
if(NOT TARGET quadfx_train_ppo OR NOT GTest_FOUND)
  return()
endif()
include(GoogleTest)

add_executable(quadfx_test_train_ppo test_ppo.cpp)
target_link_libraries(quadfx_test_train_ppo PRIVATE quadfx_train_ppo GTest::gtest_main)
target_compile_options(quadfx_test_train_ppo PRIVATE -Wno-shadow -Wno-conversion)
gtest_discover_tests(quadfx_test_train_ppo TEST_FILTER "Ppo.*" TEST_PREFIX "train."
  PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
add_test(NAME train.PpoLearning.LearnsToReachTarget
  COMMAND quadfx_test_train_ppo --gtest_filter=PpoLearning.*)
set_tests_properties(train.PpoLearning.LearnsToReachTarget PROPERTIES LABELS functional TIMEOUT 120)

if(TARGET quadfx_train_env)
  # The reward's terms against hand computations (no LibTorch, no simulation).
  add_executable(quadfx_test_train_reward test_reward.cpp)
  target_link_libraries(quadfx_test_train_reward PRIVATE quadfx_train_env GTest::gtest_main)
  gtest_discover_tests(quadfx_test_train_reward TEST_PREFIX "train." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

  add_executable(quadfx_test_train_env test_env.cpp test_mirror.cpp)
  target_link_libraries(quadfx_test_train_env PRIVATE quadfx_train_env GTest::gtest_main)
  gtest_discover_tests(quadfx_test_train_env TEST_PREFIX "train." PROPERTIES LABELS functional
    DISCOVERY_TIMEOUT 60)
endif()

# CI smoke: a few PPO iterations, resume, a tiny estimator, a tiny decision-table sweep, export and
# codegen into the build tree.
if(TARGET quadfx-train AND TARGET quadfx-codegen AND TARGET quadfx-sim)
  add_test(NAME train.smoke_regenerate
    COMMAND bash ${PROJECT_SOURCE_DIR}/host_sim/train/regenerate-weights.sh --smoke
            $<TARGET_FILE_DIR:quadfx-train> ${CMAKE_CURRENT_BINARY_DIR}/smoke)
  set_tests_properties(train.smoke_regenerate PROPERTIES LABELS functional TIMEOUT 240)
  # Bad command lines: exit 2 with a message naming the option, nothing written.
  add_test(NAME train.cli_errors
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_errors_test.sh $<TARGET_FILE:quadfx-train> ${CMAKE_CURRENT_BINARY_DIR}/cli_errors)
  set_tests_properties(train.cli_errors PROPERTIES LABELS unit TIMEOUT 60)
  # The recipe's one home: quadfx-train's defaults and regenerate-weights.sh's stages are recipe.json's.
  add_test(NAME train.recipe_one_home
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/recipe_test.sh $<TARGET_FILE:quadfx-train> ${PROJECT_SOURCE_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/recipe)
  set_tests_properties(train.recipe_one_home PROPERTIES LABELS functional TIMEOUT 300)
  # One process's shards on 2 learner threads train what they train on one, bit for bit.
  add_test(NAME train.learner_threads_bit_identical
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_shards_test.sh threads $<TARGET_FILE:quadfx-train> none
            ${CMAKE_CURRENT_BINARY_DIR}/learner_threads)
  set_tests_properties(train.learner_threads_bit_identical PROPERTIES LABELS functional TIMEOUT 300)
  # 2 MPI ranks x 128 envs train what one process with 256 envs and --shards 2 trains, bit for
  # bit (also the CI's 2-rank smoke run on localhost).
  if(QUADFX_TRAIN_MPI AND MPIEXEC_EXECUTABLE)
    add_test(NAME train.mpi_two_ranks_bit_identical
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_shards_test.sh policy $<TARGET_FILE:quadfx-train> ${MPIEXEC_EXECUTABLE}
              ${CMAKE_CURRENT_BINARY_DIR}/mpi_shards)
    set_tests_properties(train.mpi_two_ranks_bit_identical PROPERTIES LABELS functional TIMEOUT 300)
    # The same for the estimator (2 ranks x 4 envs against 8 envs and --shards 2; resume; export).
    add_test(NAME train.mpi_estimator_two_ranks_bit_identical
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_shards_test.sh estimator $<TARGET_FILE:quadfx-train> ${MPIEXEC_EXECUTABLE}
              ${CMAKE_CURRENT_BINARY_DIR}/mpi_estimator ${PROJECT_SOURCE_DIR}/weights/policy.safetensors)
    set_tests_properties(train.mpi_estimator_two_ranks_bit_identical PROPERTIES LABELS functional TIMEOUT 300)
  endif()
endif()

# The committed decision table is what the sweep's rule picks from the committed sweep runs.
find_package(Python3 COMPONENTS Interpreter QUIET)
if(Python3_Interpreter_FOUND)
  set(_sweep ${PROJECT_SOURCE_DIR}/host_sim/train/sweep_decision_table.py)
  add_test(NAME train.decision_table_from_sweep
    COMMAND sh -c "'${Python3_EXECUTABLE}' '${_sweep}' --from-csv '${PROJECT_SOURCE_DIR}/host_sim/train/results/decision_sweep.csv' --out '${CMAKE_CURRENT_BINARY_DIR}/decision_table_from_sweep.json' > /dev/null && cmp '${CMAKE_CURRENT_BINARY_DIR}/decision_table_from_sweep.json' '${PROJECT_SOURCE_DIR}/weights/decision_table.json'")
  set_tests_properties(train.decision_table_from_sweep PROPERTIES LABELS unit)
  # The rule on synthetic runs, and the report deriving its tables with the same rule.
  add_test(NAME train.decision_rule
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_decision_rule.py ${PROJECT_SOURCE_DIR})
  set_tests_properties(train.decision_rule PROPERTIES LABELS unit)
  # Its shape: lower on slipperier floors and at higher speeds, nominal standing; and the check
  # itself refuses a table that breaks it.
  add_test(NAME train.decision_table_shape
    COMMAND ${Python3_EXECUTABLE} ${_sweep} --check ${PROJECT_SOURCE_DIR}/weights/decision_table.json)
  set_tests_properties(train.decision_table_shape PROPERTIES LABELS unit)
  add_test(NAME train.decision_table_shape_refuses
    COMMAND sh -c "printf '%s' '{\"friction_axis\": [0.1, 1], \"speed_axis_mps\": [0, 1], \"com_height_offset_m\": [[0, 0], [0, -0.05]]}' > bad_table.json; '${Python3_EXECUTABLE}' '${_sweep}' --check bad_table.json 2> err.txt; test $? -eq 1 && grep -q 'below the more slippery' err.txt"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(train.decision_table_shape_refuses PROPERTIES LABELS unit)
  if(TARGET quadfx-sim)
    add_test(NAME train.contact_by_phase
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/contact_by_phase_test.sh $<TARGET_FILE:quadfx-sim>
              ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/host_sim/train/contact_by_phase.py
              ${CMAKE_CURRENT_BINARY_DIR}/contact_by_phase)
    set_tests_properties(train.contact_by_phase PROPERTIES LABELS functional)
    # measure_targets.py exits 0 only when every target it ran is met, 1 on a miss. A met row
    # (lateral tracking, seeds 3 - 4, 4 s: 0.292 m/s for 0.3) and a row that cannot be met (trot
    # 2.5 m/s measured over 2 - 3 s: the 0.5 m/s^2 command shaping has reached 1.5 m/s by then)
    # check both exits.
    set(_targets ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/host_sim/train/measure_targets.py --sim $<TARGET_FILE:quadfx-sim> --jobs 2)
    add_test(NAME train.measure_targets_met COMMAND ${_targets} --only track_lateral --seeds 2 --first-seed 3 --seconds 4)
    set_tests_properties(train.measure_targets_met PROPERTIES LABELS functional)
    add_test(NAME train.measure_targets_miss_exits_1
      COMMAND sh -c "\"$0\" \"$@\"; test $? -eq 1" ${_targets} --only speed_2.5 --seeds 1 --seconds 3)
    set_tests_properties(train.measure_targets_miss_exits_1 PROPERTIES LABELS functional)
  endif()
endif()
