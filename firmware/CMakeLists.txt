# Portable controller core (host and board), link protocol, HAL and boards.
foreach(part core link hal drivers boards app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
