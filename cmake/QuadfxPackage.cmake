# Install rules and package files: `cmake --install <build> --prefix <prefix>` writes
#
#   <prefix>/include/quadfx/{kernels,fw,link,app,hal,drivers,weights}/   headers
#   <prefix>/lib/libquadfx_*.a                                          the libraries
#   <prefix>/bin/quadfx-codegen                                         the code generator (host)
#   <prefix>/lib/cmake/quadfx/                                          the package config, version,
#                                                   one targets file per component, QuadfxCodegen.cmake
#                                                   (quadfx_add_model) and, for a cross build,
#                                                   QuadfxTarget.cmake (quadfx_add_firmware, ..._target_test)
#   <prefix>/share/quadfx/cmake/toolchains/arm-none-eabi.cmake          the cross toolchain file
#   <prefix>/share/quadfx/boards/<board>/                               the board's linker script and the
#                                                   sections.ld it includes (cross)
#   <prefix>/share/quadfx/weights/                                      specs, safetensors, calibration
#                                                   sets, decision table, reports (what quadfx-sim looks for)
#   <prefix>/share/quadfx/{report,train}/, plot_rewards.py              the simulator's and trainer's scripts
#
# Components (find_package(quadfx CONFIG REQUIRED COMPONENTS ...)):
#   kernels  quadfx::kernels                       header-only fixed-point kernels
#   codegen  quadfx::quadfx-codegen                the generator (host installs; a cross build finds a
#                                                  host one: QUADFX_CODEGEN_EXECUTABLE or PATH)
#   core     quadfx::fw_core (+ quadfx::eigen)     the portable controller core, no networks
#   app      quadfx::app quadfx::link quadfx::hal  the control loop, the link protocol, the board
#            (quadfx::drivers on cross builds)
#   weights  quadfx::weights                       the shipped networks (needs core)
include_guard(GLOBAL)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(QUADFX_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/quadfx)
set(QUADFX_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/quadfx)
set(_quadfx_components "")

function(_quadfx_install_headers dir)
  install(DIRECTORY ${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
endfunction()

# Link-only helpers every static library names (they add nothing to a user's compile).
install(TARGETS quadfx_warnings quadfx_embedded_flags EXPORT quadfx-common-targets)
install(EXPORT quadfx-common-targets NAMESPACE quadfx:: DESTINATION ${QUADFX_INSTALL_CMAKEDIR}
        FILE quadfx-common-targets.cmake)

# kernels
install(TARGETS quadfx_kernels EXPORT quadfx-kernels-targets)
_quadfx_install_headers(${PROJECT_SOURCE_DIR}/kernels/include)
list(APPEND _quadfx_components kernels)

# core
if(TARGET quadfx_fw_core)
  install(TARGETS quadfx_eigen quadfx_fw_core EXPORT quadfx-core-targets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  _quadfx_install_headers(${PROJECT_SOURCE_DIR}/firmware/core/include)
  list(APPEND _quadfx_components core)
endif()

# app: loop, link protocol, HAL surface and the board library (+ the board's drivers)
if(TARGET quadfx_app)
  set_target_properties(quadfx_board PROPERTIES EXPORT_NAME hal)
  set(_app_targets quadfx_link quadfx_hal_api quadfx_board quadfx_app)
  foreach(part link hal app)
    _quadfx_install_headers(${PROJECT_SOURCE_DIR}/firmware/${part}/include)
  endforeach()
  if(TARGET quadfx_drivers)
    list(APPEND _app_targets quadfx_drivers)
    _quadfx_install_headers(${PROJECT_SOURCE_DIR}/firmware/drivers/include)
  endif()
  install(TARGETS ${_app_targets} EXPORT quadfx-app-targets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  list(APPEND _quadfx_components app)
  if(CMAKE_CROSSCOMPILING AND QUADFX_BOARD_LINKER_SCRIPT)
    # The board's memory map and the sections it INCLUDEs (firmware/boards/common/sections.ld),
    # one folder: the link searches it (-L, QUADFX_BOARD_LINKER_DIR in cmake/quadfxConfig.cmake.in).
    install(FILES ${QUADFX_BOARD_LINKER_SCRIPT} ${QUADFX_BOARD_LINKER_DIR}/sections.ld
            DESTINATION ${QUADFX_INSTALL_DATADIR}/boards/${QUADFX_BOARD})
    # A board folder's own headers (firmware/boards/<dir>/include: e.g. its clocks).
    if(IS_DIRECTORY ${PROJECT_SOURCE_DIR}/firmware/boards/${QUADFX_BOARD_DIR}/include)
      _quadfx_install_headers(${PROJECT_SOURCE_DIR}/firmware/boards/${QUADFX_BOARD_DIR}/include)
    endif()
    get_filename_component(QUADFX_PACKAGE_LINKER_SCRIPT ${QUADFX_BOARD_LINKER_SCRIPT} NAME)
    install(FILES ${PROJECT_SOURCE_DIR}/cmake/QuadfxTarget.cmake DESTINATION ${QUADFX_INSTALL_CMAKEDIR})
  endif()
endif()

# weights
if(TARGET quadfx_weights)
  install(TARGETS quadfx_weights EXPORT quadfx-weights-targets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(FILES ${QUADFX_WEIGHTS_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/quadfx/weights)
  _quadfx_install_headers(${PROJECT_SOURCE_DIR}/weights/include)
  list(APPEND _quadfx_components weights)
endif()
# The weights folder the simulator and the trainer read (<prefix>/share/quadfx/weights).
install(DIRECTORY ${PROJECT_SOURCE_DIR}/weights/ DESTINATION ${QUADFX_INSTALL_DATADIR}/weights
        FILES_MATCHING PATTERN "*.spec.json" PATTERN "*.safetensors" PATTERN "decision_table.json"
                       PATTERN "*.report.md" PATTERN "*.report.json"
        PATTERN "include" EXCLUDE PATTERN "src" EXCLUDE PATTERN "quadfx" EXCLUDE)

# codegen (host)
if(TARGET quadfx-codegen)
  install(TARGETS quadfx-codegen EXPORT quadfx-codegen-targets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  list(APPEND _quadfx_components codegen)
endif()
install(FILES ${PROJECT_SOURCE_DIR}/cmake/QuadfxCodegen.cmake DESTINATION ${QUADFX_INSTALL_CMAKEDIR})

# Simulator, HIL bridge and trainer (host tools, no CMake targets for users) and the scripts
# they find beside themselves (host_sim/src/controllers.cpp, main.cpp, train/src/trainer_common.cpp).
foreach(tool quadfx-sim quadfx-hil quadfx-train)
  if(TARGET ${tool})
    install(TARGETS ${tool} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()
if(TARGET quadfx-sim)
  install(FILES ${PROJECT_SOURCE_DIR}/host_sim/report/report.py ${PROJECT_SOURCE_DIR}/host_sim/report/ci_grid.json
                ${PROJECT_SOURCE_DIR}/host_sim/report/paper_grid.json
          DESTINATION ${QUADFX_INSTALL_DATADIR}/report)
  install(FILES ${PROJECT_SOURCE_DIR}/host_sim/train/sweep_decision_table.py DESTINATION ${QUADFX_INSTALL_DATADIR}/train)
endif()
if(TARGET quadfx-train)
  install(FILES ${PROJECT_SOURCE_DIR}/host_sim/train/plot_rewards.py DESTINATION ${QUADFX_INSTALL_DATADIR})
endif()

install(FILES ${PROJECT_SOURCE_DIR}/cmake/toolchains/arm-none-eabi.cmake
        DESTINATION ${QUADFX_INSTALL_DATADIR}/cmake/toolchains)

foreach(c IN LISTS _quadfx_components)
  install(EXPORT quadfx-${c}-targets NAMESPACE quadfx:: DESTINATION ${QUADFX_INSTALL_CMAKEDIR}
          FILE quadfx-${c}-targets.cmake)
endforeach()

# What the package config (cmake/quadfxConfig.cmake.in) checks against the user's build.
set(QUADFX_PACKAGE_COMPONENTS ${_quadfx_components})
if(CMAKE_CROSSCOMPILING)
  set(QUADFX_PACKAGE_CROSS ON)
else()
  set(QUADFX_PACKAGE_CROSS OFF)
endif()
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/quadfxConfig.cmake.in
  ${PROJECT_BINARY_DIR}/quadfxConfig.cmake INSTALL_DESTINATION ${QUADFX_INSTALL_CMAKEDIR})
# ARCH_INDEPENDENT: the headers suit any build; the package config itself refuses libraries of
# another processor, with the reason (a 32-bit cross install in a host build, or the reverse).
write_basic_package_version_file(${PROJECT_BINARY_DIR}/quadfxConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${PROJECT_BINARY_DIR}/quadfxConfig.cmake ${PROJECT_BINARY_DIR}/quadfxConfigVersion.cmake
        DESTINATION ${QUADFX_INSTALL_CMAKEDIR})
