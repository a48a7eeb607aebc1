# Header-only fixed-point kernels (see kernels/include/quadfx/kernels). Plain C++17: no Eigen,
# no heap, no exceptions. Exported as quadfx::kernels.
add_library(quadfx_kernels INTERFACE)
add_library(quadfx::kernels ALIAS quadfx_kernels)
target_include_directories(quadfx_kernels INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_compile_features(quadfx_kernels INTERFACE cxx_std_17)
set_target_properties(quadfx_kernels PROPERTIES EXPORT_NAME kernels)
