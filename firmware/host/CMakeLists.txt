# probe_fw_host: the simulated board and run loop shared by probe-fw,
# probe-eval and the tests. probe-fw: the firmware on the host.
add_library(probe_fw_host STATIC sim_board.cpp run.cpp)
probe_target(probe_fw_host)
target_include_directories(probe_fw_host PUBLIC include)
target_link_libraries(probe_fw_host PUBLIC firmware hal_sim hal_trace probe_io)
target_compile_definitions(probe_fw_host PRIVATE
  PROBE_SIM_CALIBRATION_BLOB="${PROJECT_SOURCE_DIR}/tools/probe-calib/sim_probe_calib.bin")

add_executable(probe-fw main.cpp)
probe_target(probe-fw)
target_link_libraries(probe-fw PRIVATE probe_fw_host hal_linux CLI11::CLI11)
