# Cross toolchain for Cortex-M with arm-none-eabi-gcc (Debian's gcc-arm-none-eabi + newlib).
# The CPU is passed in by the preset: QUADFX_ARM_CPU (cortex-m4 | cortex-m7 | cortex-m33 |
# cortex-m55), QUADFX_ARM_FPU (fpv4-sp-d16 | fpv5-d16 | fpv5-sp-d16 | auto) and QUADFX_BOARD
# (mps2-an386 | mps2-an500 | mps2-an505 | mps3-an547).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(QUADFX_ARM_CPU "cortex-m4" CACHE STRING "Cortex-M core passed to -mcpu")
set(QUADFX_ARM_FPU "fpv4-sp-d16" CACHE STRING "FPU passed to -mfpu")
set(QUADFX_BOARD "mps2-an386" CACHE STRING "Board folder under firmware/boards")

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_AR arm-none-eabi-ar)
set(CMAKE_OBJCOPY arm-none-eabi-objcopy)
set(CMAKE_SIZE arm-none-eabi-size)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(_quadfx_arch "-mcpu=${QUADFX_ARM_CPU} -mthumb -mfpu=${QUADFX_ARM_FPU} -mfloat-abi=hard")
set(CMAKE_C_FLAGS_INIT "${_quadfx_arch} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT "${_quadfx_arch} -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti -fno-threadsafe-statics")
set(CMAKE_ASM_FLAGS_INIT "${_quadfx_arch}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${_quadfx_arch} -Wl,--gc-sections")

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
