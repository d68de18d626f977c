# hal_cortexm: the bare-metal Cortex-M4F backend (qemu mps2-an386): startup,
# semihosting console, exit and host files, formatter, SysTick clock and
# 204.8 Hz tick scheduler, CMSDK UART, GPIO and watchdog, PL022 SPI
# master; and the functions that turn sources into a checked, size-reported
# image and a qemu test.
probe_path_library(hal_cortexm
  semihost.cpp
  format.cpp
  systick_clock.cpp
  tick_scheduler.cpp
  cmsdk_uart.cpp
  cmsdk_gpio.cpp
  pl022_spi.cpp
  memory_storage.cpp
  watchdog.cpp
  stack.cpp)
target_include_directories(hal_cortexm PUBLIC include)
target_link_libraries(hal_cortexm PUBLIC hal)

# Startup (vector table, reset and fault handlers) and the runtime stubs.
# An OBJECT library: its objects go straight into each image, so the vector
# table (referenced by nothing) and the operator delete traps are always the
# ones linked, whatever the archive order.
add_library(hal_cortexm_startup OBJECT startup.cpp runtime.cpp)
probe_target(hal_cortexm_startup)
target_link_libraries(hal_cortexm_startup PUBLIC hal_cortexm)

include(cmake/cortexm.cmake)

# Self-tests of this backend (a fault ends the run with the fault's exit code,
# the formatter prints known values exactly, ...): tests/hal/cortexm, added by
# the top-level CMakeLists.txt.
