# Bullet host simulator (quadfx-sim), HIL bridge and trainer (host only).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/train/CMakeLists.txt AND NOT "train" IN_LIST QUADFX_SKIP)
  add_subdirectory(train)
endif()
