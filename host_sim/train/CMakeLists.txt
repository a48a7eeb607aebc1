# quadfx-train: PPO (LibTorch) for the locomotion policy, supervised LSTM friction estimator,
# export through the project's safetensors writer and quadfx-codegen.
if(NOT Torch_FOUND)
  quadfx_note_component("trainer" "left out" "(LibTorch not found: install libtorch-dev)")
  return()
endif()

# Shards of the environments and their ordered sums (shards.hpp): in one process, or one per
# MPI rank when MPI is found (QUADFX_USE_MPI=OFF builds without it; the trainer is the same
# single process then).
option(QUADFX_USE_MPI "quadfx-train policy --mpi: run as the ranks of an MPI job (if MPI is found)" ON)
add_library(quadfx_train_shards STATIC src/shards.cpp)
target_include_directories(quadfx_train_shards PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(quadfx_train_shards PRIVATE quadfx_warnings)
set(QUADFX_TRAIN_MPI OFF CACHE INTERNAL "quadfx-train built with MPI")
if(QUADFX_USE_MPI)
  find_package(MPI COMPONENTS C QUIET)
  if(MPI_C_FOUND)
    set(QUADFX_TRAIN_MPI ON CACHE INTERNAL "quadfx-train built with MPI")
    target_sources(quadfx_train_shards PRIVATE src/mpi_shards.cpp)
    target_compile_definitions(quadfx_train_shards PRIVATE QUADFX_WITH_MPI)
    target_link_libraries(quadfx_train_shards PRIVATE MPI::MPI_C)
  endif()
endif()
if(QUADFX_TRAIN_MPI)
  quadfx_note_component("trainer MPI" "built" "(quadfx-train policy --mpi, ${MPIEXEC_EXECUTABLE})")
else()
  quadfx_note_component("trainer MPI" "left out" "(no MPI: install libopenmpi-dev openmpi-bin)")
endif()

# PPO core: the only LibTorch translation units of the algorithm (LibTorch TUs compile slowly).
add_library(quadfx_train_ppo STATIC src/ppo.cpp src/normalizer.cpp src/runner.cpp src/sharded_gradient.cpp)
target_include_directories(quadfx_train_ppo PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(quadfx_train_ppo PUBLIC torch quadfx_train_shards PRIVATE quadfx_warnings)
# LibTorch headers are noisy under the project's warning set.
target_compile_options(quadfx_train_ppo PRIVATE -Wno-shadow -Wno-conversion -Wno-unused-parameter)

set(QUADFX_TRAIN_ENV_READY OFF)
if(TARGET quadfx_sim AND TARGET quadfx_codegen_lib AND TARGET CLI11::CLI11 AND TARGET nlohmann_json::nlohmann_json)
  set(QUADFX_TRAIN_ENV_READY ON)
endif()
if(NOT QUADFX_TRAIN_ENV_READY)
  quadfx_note_component("trainer" "partial" "(PPO core only: needs quadfx_sim, quadfx_codegen_lib, CLI11, nlohmann-json for quadfx-train)")
  return()
endif()
quadfx_note_component("trainer" "built" "(quadfx-train)")

# The environment side is free of LibTorch (fast to compile, testable without it).
add_library(quadfx_train_env STATIC src/locomotion_env.cpp src/locomotion_env_state.cpp src/reward.cpp src/mirror.cpp)
target_include_directories(quadfx_train_env PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(quadfx_train_env PUBLIC quadfx_sim quadfx_train_shards PRIVATE quadfx_warnings)

find_package(Threads REQUIRED)
# The recipe (Table 4 and the stages) compiled in: quadfx-train's PPO defaults are the file's.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/recipe.json)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/recipe.json QUADFX_RECIPE_TEXT)
configure_file(src/recipe_text.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/recipe_text.cpp @ONLY)

# One LibTorch translation unit per sub-command, and what they share.
add_executable(quadfx-train src/main.cpp src/trainer_common.cpp src/policy.cpp src/estimator.cpp src/eval.cpp src/estimator_data.cpp src/recipe_stages.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/recipe_text.cpp)
target_link_libraries(quadfx-train PRIVATE quadfx_train_ppo quadfx_train_env quadfx_modelio CLI11::CLI11 ${CMAKE_DL_LIBS}
  nlohmann_json::nlohmann_json Threads::Threads)
# plot_rewards.py is found from the executable (no source path is compiled in).
if(TARGET quadfx-codegen)
  add_dependencies(quadfx-train quadfx-codegen)  # export runs the codegen found beside quadfx-train
endif()
