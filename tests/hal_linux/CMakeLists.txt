# Tests of the Linux board backend (hal/linux): fakes at the system-call and
# GPIO seams (this machine has no spidev, GPIO or CAN), real ptys for serial.
probe_test(test_hal_linux
  SOURCES spi_test.cpp gpio_test.cpp serial_test.cpp can_test.cpp config_test.cpp clock_test.cpp
  LIBS hal_linux probe_io util)
target_compile_definitions(test_hal_linux PRIVATE
  HAL_LINUX_EXAMPLE_TOML="${PROJECT_SOURCE_DIR}/hal/linux/probe.example.toml"
  HAL_LINUX_EXAMPLE_DIR="${PROJECT_SOURCE_DIR}/hal/linux")

# The board run (probe-fw --hal linux) end to end on simulated chips behind
# the system calls (sim_kernel.hpp).
probe_test(test_board_run SOURCES board_run_test.cpp
  LIBS probe_fw_board probe_sim_core comms_rs485 test_common)
target_compile_definitions(test_board_run PRIVATE
  PROBE_SIM_CALIB="${PROJECT_SOURCE_DIR}/tools/probe-calib/sim_probe_calib.bin"
  PROBE_FW_BIN="$<TARGET_FILE:probe-fw>")
add_dependencies(test_board_run probe-fw)
