# hal: the interfaces (probe path) and the backends.
probe_path_library(hal status.cpp)
target_include_directories(hal PUBLIC include)

# Simulated backend: clock, SPI bus, register-level ADIS16448. Builds for both
# targets (the Cortex-M4 image compiles the chip model in).
add_subdirectory(sim)

if(PROBE_HOST)
  # Record/replay of SPI traffic (host: file I/O).
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/trace/CMakeLists.txt)
    add_subdirectory(trace)
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/linux/CMakeLists.txt)
    add_subdirectory(linux)
  endif()
else()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cortexm/CMakeLists.txt)
    add_subdirectory(cortexm)
  endif()
endif()
