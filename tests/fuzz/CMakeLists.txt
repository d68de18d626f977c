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
