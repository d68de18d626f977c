# The board run (probe-fw --hal linux) end to end on simulated chips behind
# the system calls (sim_kernel.hpp).
probe_test(test_board_run SOURCES board_run_test.cpp
  LIBS probe_fw_board probe_sim_core comms_rs485 test_common)
target_compile_definitions(test_board_run PRIVATE
  PROBE_SIM_CALIB="${PROJECT_SOURCE_DIR}/tools/probe-calib/sim_probe_calib.bin"
  PROBE_CALIB_V1_BLOB="${PROJECT_SOURCE_DIR}/tests/data/calibration/sim_probe_calib_v1.bin"
  PROBE_FW_BIN="$<TARGET_FILE:probe-fw>")
add_dependencies(test_board_run probe-fw)
