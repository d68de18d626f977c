# probe_fw_host: the simulated board and run loop shared by probe-fw,
# probe-eval and the tests.
add_library(probe_fw_host STATIC sim_board.cpp run.cpp)
probe_target(probe_fw_host)
target_include_directories(probe_fw_host PUBLIC include)
target_link_libraries(probe_fw_host PUBLIC firmware hal_sim hal_trace probe_io PRIVATE probe_calib_file)
target_compile_definitions(probe_fw_host PRIVATE
  PROBE_SIM_CALIBRATION_BLOB="${PROJECT_SOURCE_DIR}/tools/probe-calib/sim_probe_calib.bin")

# probe_fw_link: the surface link on a host port (--rs485: tty/pty or file).
add_library(probe_fw_link STATIC link.cpp)
probe_target(probe_fw_link)
target_link_libraries(probe_fw_link PUBLIC probe_fw_host hal_linux)

# probe_fw_links: probe-fw's Modbus RTU slave (--rs485-mode modbus) and CAN
# tool bus (--can IF) links, and the one Tick -> register values mapping.
add_library(probe_fw_links STATIC modbus_link.cpp can_link.cpp tool_links.cpp)
probe_target(probe_fw_links)
target_include_directories(probe_fw_links PUBLIC include)
target_link_libraries(probe_fw_links PUBLIC probe_fw_host comms_modbus comms_can hal_linux hal_sim_can
  PRIVATE CLI11::CLI11)

# probe_fw_board: the board run of probe-fw --hal linux (fw_host/board_run.hpp),
# seams injectable for the tests.
add_library(probe_fw_board STATIC board_run.cpp)
probe_target(probe_fw_board)
target_link_libraries(probe_fw_board PUBLIC probe_fw_host hal_linux)
