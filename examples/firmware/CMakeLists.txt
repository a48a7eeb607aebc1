# tiny-fw: a firmware built on the installed quadfx package (not part of quadfx's own build).
#
# Host:
#   cmake -S examples/firmware -B build/example-host -DCMAKE_PREFIX_PATH=<host prefix>
# Cortex-M4 (QEMU mps2-an386), with the toolchain file the package installs and the code
# generator of a host install:
#   cmake -S examples/firmware -B build/example-m4 -DCMAKE_PREFIX_PATH=<m4 prefix>
#         -DCMAKE_TOOLCHAIN_FILE=<m4 prefix>/share/quadfx/cmake/toolchains/arm-none-eabi.cmake
#         -DQUADFX_CODEGEN_EXECUTABLE=<host prefix>/bin/quadfx-codegen
# then `cmake --build <dir>` and `ctest --test-dir <dir>` (examples/README.md).
cmake_minimum_required(VERSION 3.22)
project(quadfx_example_firmware VERSION 1.0 LANGUAGES C CXX)
enable_testing()

find_package(quadfx 0.1 CONFIG REQUIRED COMPONENTS kernels codegen core app)

# Our own network: quadfx-codegen turns model/tiny_policy.{safetensors,calib.safetensors,
# spec.json} into the model's header, source and golden vectors in <build>/tiny_models/quadfx/weights/.
quadfx_add_model(tiny_models SPECS ${CMAKE_CURRENT_SOURCE_DIR}/model/tiny_policy.spec.json)
target_link_libraries(tiny_models PRIVATE quadfx::embedded_flags)

if(CMAKE_CROSSCOMPILING)
  # The package's board support: startup, linker script, the heap/exception check, the .bin.
  quadfx_add_firmware(tiny-fw SOURCES main.cpp LIBS tiny_models quadfx::app STACK_SIZE 16384)
  quadfx_add_target_test(tiny-fw TEST_NAME example.tiny_fw TIMEOUT 120)
else()
  add_executable(tiny-fw main.cpp)
  target_link_libraries(tiny-fw PRIVATE tiny_models quadfx::app quadfx::hal quadfx::embedded_flags)
  add_test(NAME example.tiny_fw COMMAND tiny-fw)
endif()
