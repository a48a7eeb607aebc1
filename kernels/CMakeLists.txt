# Header-only fixed-point kernels (owned by the kernels work; see kernels/include/quadfx/kernels).
add_library(quadfx_kernels INTERFACE)
add_library(quadfx::kernels ALIAS quadfx_kernels)
target_include_directories(quadfx_kernels INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(quadfx_kernels INTERFACE quadfx_eigen)
