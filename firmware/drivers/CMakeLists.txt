# Board peripheral drivers (cross builds only): the CMSDK APB UART of the MPS2 boards; the
# STM32F4 USART, timers and NVIC (stm32f405).
if(NOT CMAKE_CROSSCOMPILING)
  return()
endif()
add_library(quadfx_drivers STATIC src/cmsdk_uart.cpp src/stm32f4.cpp)
add_library(quadfx::drivers ALIAS quadfx_drivers)
target_include_directories(quadfx_drivers PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
set_target_properties(quadfx_drivers PROPERTIES EXPORT_NAME drivers)
target_link_libraries(quadfx_drivers PRIVATE quadfx_embedded_flags quadfx_warnings)
