# Tests of the Linux board backend (hal/linux): fakes at the system-call and
# GPIO seams (this machine has no spidev, GPIO or CAN), real ptys for serial.
probe_test(test_hal_linux
  SOURCES spi_test.cpp gpio_test.cpp serial_test.cpp can_test.cpp config_test.cpp clock_test.cpp
  LIBS hal_linux probe_io util)
target_compile_definitions(test_hal_linux PRIVATE
  HAL_LINUX_EXAMPLE_TOML="${PROJECT_SOURCE_DIR}/hal/linux/probe.example.toml"
  HAL_LINUX_EXAMPLE_DIR="${PROJECT_SOURCE_DIR}/hal/linux")
