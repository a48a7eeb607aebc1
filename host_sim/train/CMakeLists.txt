# quadfx-train: PPO (LibTorch) for the locomotion policy, supervised LSTM friction estimator,
# export through the project's safetensors writer and quadfx-codegen.
if(NOT Torch_FOUND)
  quadfx_note_component("trainer" "left out" "(LibTorch not found: install libtorch-dev)")
  return()
endif()

# PPO core: the only LibTorch translation unit of the algorithm (LibTorch TUs compile slowly).
add_library(quadfx_train_ppo STATIC src/ppo.cpp)
target_include_directories(quadfx_train_ppo PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(quadfx_train_ppo PUBLIC torch PRIVATE quadfx_warnings)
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
add_library(quadfx_train_env STATIC src/locomotion_env.cpp src/reward.cpp src/mirror.cpp)
target_include_directories(quadfx_train_env PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(quadfx_train_env PUBLIC quadfx_sim PRIVATE quadfx_warnings)

find_package(Threads REQUIRED)
# One LibTorch translation unit per sub-command, and what they share.
add_executable(quadfx-train src/main.cpp src/trainer_common.cpp src/policy.cpp src/estimator.cpp src/eval.cpp)
target_link_libraries(quadfx-train PRIVATE quadfx_train_ppo quadfx_train_env quadfx_modelio CLI11::CLI11 ${CMAKE_DL_LIBS}
  nlohmann_json::nlohmann_json Threads::Threads)
# plot_rewards.py is found from the executable (no source path is compiled in).
if(TARGET quadfx-codegen)
  add_dependencies(quadfx-train quadfx-codegen)  # export runs the codegen found beside quadfx-train
endif()
