# Dual-IMU downhole probe firmware: top-level build.
# Presets (CMakePresets.json): `host` (build/host, tests and host tools) and
# `cortex-m4` (build/cortex-m4, probe-path libraries and the qemu image).
cmake_minimum_required(VERSION 3.25)
project(probe VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(cmake/probe.cmake)

if(CMAKE_CROSSCOMPILING)
  set(PROBE_HOST OFF)
  # Tests in the cross build run images under qemu (tests/hal/cortexm, tests/firmware/mcu).
  enable_testing()
  # Static stack data beside every object: <obj>.su (frame per function) and
  # <obj>.ci (call graph + frames, VCG), read by scripts/stack-usage.sh.
  # Neither flag changes the generated code (hal/cortexm/README.md, "Static
  # stack analysis").
  option(PROBE_STACK_USAGE "write .su/.ci stack data for scripts/stack-usage.sh" ON)
  if(PROBE_STACK_USAGE)
    add_compile_options($<$<COMPILE_LANGUAGE:C,CXX>:-fstack-usage>
                        $<$<COMPILE_LANGUAGE:C,CXX>:-fcallgraph-info=su>)
  endif()
else()
  set(PROBE_HOST ON)
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  include(CTest)
  # Host tools' command lines.
  find_package(CLI11 CONFIG REQUIRED)
endif()

# Probe path: builds for the host and for the Cortex-M4F.
add_subdirectory(mathf)
add_subdirectory(hal)
add_subdirectory(drivers/adis16448)
foreach(dir fusion anfis comms/rs485 comms/modbus comms/can)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
add_subdirectory(firmware)

if(PROBE_HOST)
  add_subdirectory(host)
  add_subdirectory(tools)
  add_subdirectory(bench)
  if(BUILD_TESTING)
    add_subdirectory(tests)
  endif()
else()
  # The cross build's own tests, images run in qemu: hal_cortexm's
  # self-tests and the firmware images' (tests/README.md).
  add_subdirectory(tests/hal/cortexm)
  add_subdirectory(tests/firmware/mcu)
endif()
