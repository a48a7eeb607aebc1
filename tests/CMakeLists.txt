# Tests, split by kind with CTest labels: unit, functional, closedloop, target.
# Each area owns its folder; a folder appears here once it has a CMakeLists.txt.
foreach(area kernels codegen firmware link sim train target docs viewer)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt AND NOT area IN_LIST QUADFX_SKIP)
    add_subdirectory(${area})
  endif()
endforeach()
