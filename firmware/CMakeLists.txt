# firmware: the 204.8 Hz loop (probe path); mcu/ is the Cortex-M4 image.
probe_path_library(firmware calibration_store.cpp link_calibration.cpp probe_loop.cpp surface_link.cpp)
target_include_directories(firmware PUBLIC include)
target_link_libraries(firmware PUBLIC hal adis16448 fusion comms_rs485)

if(NOT PROBE_HOST AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/mcu/CMakeLists.txt)
  add_subdirectory(mcu)
endif()
