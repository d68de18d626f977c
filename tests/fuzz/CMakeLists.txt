# Fuzz targets (libFuzzer + ASan/UBSan). They are built by run.sh with clang
# straight from the sources, whatever compiler this tree is configured with;
# ctest runs them for a bounded time (FUZZ_SECONDS, default 20 s per target)
# and skips with a message when clang++ is missing.
add_test(NAME fuzz_comms
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run.sh --work ${CMAKE_BINARY_DIR}/fuzz
          fuzz_frame_receiver fuzz_command_parser)
set_tests_properties(fuzz_comms PROPERTIES
  SKIP_RETURN_CODE 77
  TIMEOUT 600
  LABELS fuzz)

# The Modbus RTU request parser and framer (comms/modbus): its own entry so it
# runs beside fuzz_comms under ctest -j.
add_test(NAME fuzz_modbus
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run.sh --work ${CMAKE_BINARY_DIR}/fuzz fuzz_modbus_request)
set_tests_properties(fuzz_modbus PROPERTIES
  SKIP_RETURN_CODE 77
  TIMEOUT 300
  LABELS fuzz)

# The SPI trace reader (hal/trace): the recorded field traces a replay reads.
add_test(NAME fuzz_trace
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run.sh --work ${CMAKE_BINARY_DIR}/fuzz fuzz_trace_reader)
set_tests_properties(fuzz_trace PROPERTIES
  SKIP_RETURN_CODE 77
  TIMEOUT 300
  LABELS fuzz)

# The calibration blob (fusion/calibration.cpp: what the probe loads from its
# storage), the sample and truth CSV readers (host/io/csv.cpp) and the
# sample pack reader (hal/sim/sample_pack.cpp: the M4F image's input).
add_test(NAME fuzz_files
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run.sh --work ${CMAKE_BINARY_DIR}/fuzz fuzz_calibration_blob fuzz_sample_csv
          fuzz_sample_pack)
set_tests_properties(fuzz_files PROPERTIES
  SKIP_RETURN_CODE 77
  TIMEOUT 300
  LABELS fuzz)

# The numbers a user types (host/io probe/number_text.hpp, tools/common
# probe/cli_number.hpp) and probe-surface's typed commands
# (tools/probe-surface/command_text.cpp).
add_test(NAME fuzz_text
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run.sh --seconds 15 --work ${CMAKE_BINARY_DIR}/fuzz
          fuzz_number_text fuzz_command_text)
set_tests_properties(fuzz_text PROPERTIES
  SKIP_RETURN_CODE 77
  TIMEOUT 300
  LABELS fuzz)

# The settings files and --set (tools/common/settings_toml.cpp) and the
# board's probe.toml (hal/linux/src/config.cpp), seeded with
# tests/fuzz/seeds/settings.toml and hal/linux/probe.example.toml.
add_test(NAME fuzz_settings
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run.sh --seconds 15 --work ${CMAKE_BINARY_DIR}/fuzz
          fuzz_settings_toml fuzz_board_config)
set_tests_properties(fuzz_settings PROPERTIES
  SKIP_RETURN_CODE 77
  TIMEOUT 400
  LABELS fuzz)

# probe-sim's scenario loader (tools/probe-sim/src/scenario.cpp) and
# probe-wellpath's survey reader (tools/probe-wellpath/survey_csv.cpp),
# seeded with the repository's scenarios and wells.
add_test(NAME fuzz_tool_files
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run.sh --seconds 15 --work ${CMAKE_BINARY_DIR}/fuzz
          fuzz_scenario_toml fuzz_survey_csv)
set_tests_properties(fuzz_tool_files PROPERTIES
  SKIP_RETURN_CODE 77
  TIMEOUT 400
  LABELS fuzz)

# The CAN tool bus decoders (comms/can) and the ADIS16448 driver's decode of
# what the chip shifts out (drivers/adis16448).
add_test(NAME fuzz_probe_bus
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run.sh --seconds 15 --work ${CMAKE_BINARY_DIR}/fuzz
          fuzz_can_command fuzz_adis16448)
set_tests_properties(fuzz_probe_bus PROPERTIES
  SKIP_RETURN_CODE 77
  TIMEOUT 300
  LABELS fuzz)

# The probe-path parsers again, built with the flags the Cortex-M4 build
# compiles the probe path with (run.sh m4_flags: no exceptions, no RTTI, no
# thread-safe statics, no atexit, no maths errno, EIGEN_NO_MALLOC): the
# sample pack, the calibration blob, the CAN commands, the driver's decode,
# the RS485 command parser.
add_test(NAME fuzz_m4
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run.sh --seconds 10 --work ${CMAKE_BINARY_DIR}/fuzz
          fuzz_sample_pack_m4 fuzz_calibration_blob_m4 fuzz_can_command_m4 fuzz_adis16448_m4 fuzz_command_parser_m4)
set_tests_properties(fuzz_m4 PROPERTIES
  SKIP_RETURN_CODE 77
  TIMEOUT 400
  LABELS fuzz)
