# firmware: the 204.8 Hz loop (probe path) and its host entry point probe-fw.
probe_path_library(firmware probe_loop.cpp surface_link.cpp)
target_include_directories(firmware PUBLIC include)
target_link_libraries(firmware PUBLIC hal adis16448 fusion comms_rs485)

if(PROBE_HOST)
  add_subdirectory(host)
elseif(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/mcu/CMakeLists.txt)
  add_subdirectory(mcu)
endif()
