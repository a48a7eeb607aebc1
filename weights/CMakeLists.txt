# The committed output of quadfx-codegen, compiled for host and target alike.
file(GLOB QUADFX_GENERATED_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/generated/*.cpp)
add_library(quadfx_weights STATIC ${QUADFX_GENERATED_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/weights_anchor.cpp)
add_library(quadfx::weights ALIAS quadfx_weights)
target_include_directories(quadfx_weights PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/generated)
target_link_libraries(quadfx_weights PUBLIC quadfx::kernels PRIVATE quadfx_embedded_flags)
