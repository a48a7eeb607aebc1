# Helpers to build firmware images for the current board and run them in QEMU as tests.
#
#   quadfx_add_firmware(<name> SOURCES <src>... [LIBS <lib>...] [STACK_SIZE <bytes>])
#     builds <name>.elf for QUADFX_BOARD with the board's startup and linker script, then
#     <name>.bin, prints arm-none-eabi-size, writes <name>.map, and FAILS the build if the image
#     contains heap or exception support (malloc/free/new/delete/__cxa_throw...): the link
#     wraps those symbols to undefined ones, and a post-link check reads the symbol table.
#   quadfx_add_target_test(<name> [TIMEOUT <s>] [ICOUNT_SHIFT <n>] [TEST_NAME <t>])
#     registers a CTest (label "target") running the ELF in
#     qemu-system-arm -M <board> -nographic -semihosting-config enable=on,target=native
#                     -kernel <elf> -icount shift=<n>
#     QEMU's exit code is the firmware's exit status (semihosting SYS_EXIT_EXTENDED).
# Script mode (the post-link check): cmake -DELF=<elf> -DNM=<nm> -DFORBIDDEN=<list> -P QuadfxTarget.cmake
if(CMAKE_SCRIPT_MODE_FILE AND DEFINED ELF)
  cmake_minimum_required(VERSION 3.22)
  # Fails (and deletes the ELF, so the next build relinks) when the image defines or
  # references a forbidden heap/exception symbol.
  execute_process(COMMAND ${NM} ${ELF} OUTPUT_VARIABLE syms RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${NM} failed on ${ELF}")
  endif()
  string(REPLACE "\n" ";" lines "${syms}")
  set(bad "")
  foreach(line IN LISTS lines)
    string(REGEX REPLACE "^.* " "" sym "${line}")
    string(REGEX REPLACE "^__wrap_" "" base "${sym}")
    if(base IN_LIST FORBIDDEN)
      list(APPEND bad "${sym}")
    endif()
  endforeach()
  if(bad)
    file(REMOVE ${ELF})
    message(FATAL_ERROR "${ELF}: the firmware image contains heap/exception support: ${bad}")
  endif()
  return()
endif()

include_guard(GLOBAL)

if(NOT CMAKE_CROSSCOMPILING)
  return()
endif()

find_program(QUADFX_QEMU_SYSTEM_ARM qemu-system-arm)
find_program(QUADFX_ARM_SIZE arm-none-eabi-size)
find_program(QUADFX_ARM_NM arm-none-eabi-nm)
find_program(QUADFX_ARM_OBJCOPY arm-none-eabi-objcopy)

# Symbols a firmware image must never contain or reference.
set(QUADFX_FORBIDDEN_SYMBOLS
  malloc free calloc realloc _malloc_r _free_r _calloc_r _realloc_r memalign _sbrk _sbrk_r
  _Znwj _Znaj _ZdlPv _ZdaPv _ZdlPvj _ZdaPvj _ZnwjRKSt9nothrow_t _ZnajRKSt9nothrow_t
  __cxa_allocate_exception __cxa_throw __cxa_begin_catch __cxa_rethrow __gxx_personality_v0
  CACHE INTERNAL "Symbols the firmware link forbids")

set(QUADFX_TARGET_CHECK_SCRIPT ${CMAKE_CURRENT_LIST_FILE} CACHE INTERNAL "QuadfxTarget.cmake, run in script mode as the post-link check")

function(quadfx_add_firmware name)
  cmake_parse_arguments(ARG "" "STACK_SIZE" "SOURCES;LIBS" ${ARGN})
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "quadfx_add_firmware(${name}): SOURCES is empty")
  endif()
  if(NOT ARG_STACK_SIZE)
    set(ARG_STACK_SIZE 65536)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  set_target_properties(${name} PROPERTIES SUFFIX ".elf")
  target_link_libraries(${name} PRIVATE quadfx::hal quadfx::embedded_flags ${ARG_LIBS})
  set(_wraps "")
  foreach(sym IN LISTS QUADFX_FORBIDDEN_SYMBOLS)
    list(APPEND _wraps "-Wl,--wrap=${sym}")
  endforeach()
  target_link_options(${name} PRIVATE
    -T${QUADFX_BOARD_LINKER_SCRIPT} -L${QUADFX_BOARD_LINKER_DIR} -nostartfiles --specs=nano.specs
    -Wl,--defsym=__stack_size__=${ARG_STACK_SIZE}
    -Wl,-u,Reset_Handler -Wl,-u,quadfx_vector_table
    -Wl,-Map=$<TARGET_FILE_DIR:${name}>/${name}.map -Wl,--gc-sections
    ${_wraps})
  set_property(TARGET ${name} APPEND PROPERTY LINK_DEPENDS ${QUADFX_BOARD_LINKER_SCRIPT})
  add_custom_command(TARGET ${name} POST_BUILD
    COMMAND ${CMAKE_COMMAND} -DELF=$<TARGET_FILE:${name}> -DNM=${QUADFX_ARM_NM}
            "-DFORBIDDEN=${QUADFX_FORBIDDEN_SYMBOLS}" -P ${QUADFX_TARGET_CHECK_SCRIPT}
    COMMAND ${QUADFX_ARM_OBJCOPY} -O binary $<TARGET_FILE:${name}> $<TARGET_FILE_DIR:${name}>/${name}.bin
    COMMAND ${QUADFX_ARM_SIZE} $<TARGET_FILE:${name}>
    COMMENT "Checking ${name}.elf for heap/exception symbols, making ${name}.bin"
    VERBATIM)
endfunction()

function(quadfx_add_target_test name)
  # The target tests run in QEMU: without it a cross build would silently have none.
  if(NOT QUADFX_QEMU_SYSTEM_ARM)
    message(FATAL_ERROR "qemu-system-arm not found: the target tests of this cross build run in it "
                        "(scripts/install-deps.sh installs qemu-system-arm; or pass -DQUADFX_QEMU_SYSTEM_ARM=<path>)")
  endif()
  cmake_parse_arguments(ARG "" "TIMEOUT;ICOUNT_SHIFT;TEST_NAME" "" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  if(NOT DEFINED ARG_ICOUNT_SHIFT)
    set(ARG_ICOUNT_SHIFT 0)
  endif()
  if(NOT ARG_TEST_NAME)
    set(ARG_TEST_NAME ${name})
  endif()
  add_test(NAME ${ARG_TEST_NAME}
    COMMAND ${QUADFX_QEMU_SYSTEM_ARM} -M ${QUADFX_BOARD} -nographic
            -semihosting-config enable=on,target=native
            -kernel $<TARGET_FILE:${name}> -icount shift=${ARG_ICOUNT_SHIFT})
  set_tests_properties(${ARG_TEST_NAME} PROPERTIES
    LABELS target TIMEOUT ${ARG_TIMEOUT}
    FAIL_REGULAR_EXPRESSION "\\*\\*\\* (HardFault|MemManage|BusFault|UsageFault|unexpected interrupt)")
endfunction()
