# Bullet host simulator (quadfx-sim), HIL bridge and trainer (host only).
# Bullet is used here and nowhere else.
if(NOT BULLET_FOUND OR NOT nlohmann_json_FOUND OR NOT CLI11_FOUND)
  quadfx_note_component("host_sim" "NOT built" "(needs libbullet-dev, nlohmann-json3-dev, libcli11-dev)")
  return()
endif()

add_library(quadfx_sim STATIC
  src/world.cpp
  src/bullet_ground.cpp
  src/metrics.cpp
  src/controllers.cpp
  src/run.cpp
  src/episode.cpp
  src/plot.cpp
  src/cli_options.cpp
  src/replay.cpp
  src/view.cpp)
add_library(quadfx::sim ALIAS quadfx_sim)
target_include_directories(quadfx_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(quadfx_sim SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
target_link_libraries(quadfx_sim
  PUBLIC quadfx::fw_core quadfx::app quadfx::weights nlohmann_json::nlohmann_json
  PRIVATE ${BULLET_LIBRARIES} CLI11::CLI11 quadfx_warnings)

# Network controllers (src/controllers.cpp): `--float` runs codegen's FloatModel on the same
# weights (host only); the default --weights folder is found from the executable (no source
# path is compiled in).
if(TARGET quadfx_codegen_lib)
  target_link_libraries(quadfx_sim PRIVATE quadfx::modelio)
  target_compile_definitions(quadfx_sim PRIVATE QUADFX_SIM_HAVE_FLOAT_MODEL=1)
endif()

# The firmware core is built without RTTI (no typeinfo in its vtables), so UBSan's vptr check
# cannot work on fw::Controller objects: it fails to link (missing typeinfo) or reports false
# errors. Everything that links the simulator library leaves that one check out.
target_compile_options(quadfx_sim PUBLIC $<$<COMPILE_LANGUAGE:CXX>:-fno-sanitize=vptr>)

find_package(Threads REQUIRED)
add_executable(quadfx-sim src/main.cpp src/run_command.cpp src/sweep_command.cpp src/bench.cpp src/sweep.cpp)
target_link_libraries(quadfx-sim PRIVATE quadfx_sim CLI11::CLI11 Threads::Threads quadfx_warnings)
# `quadfx-sim report` runs the report generator from the source tree.
quadfx_note_component("host_sim" "built" "(quadfx_sim library, quadfx-sim)")

foreach(part train hil)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt AND NOT "${part}" IN_LIST QUADFX_SKIP)
    add_subdirectory(${part})
  endif()
endforeach()

# `quadfx-sim hil ...` forwards to the HIL bridge's command line when it is built.
if(TARGET quadfx_hil)
  target_link_libraries(quadfx-sim PRIVATE quadfx_hil)
  target_compile_definitions(quadfx-sim PRIVATE QUADFX_SIM_HAVE_HIL=1)
endif()
