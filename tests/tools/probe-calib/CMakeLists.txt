# Calibration (fusion/calibration, tools/probe-calib) and the probe-sim unit
# identity / hand tumble they rely on. The CLI and the committed simulated
# probe calibration are checked by running the binaries.
probe_test(test_calibration
  SOURCES test_blob.cpp test_methods.cpp test_sim_units.cpp test_cli.cpp
  LIBS fusion probe_calib_core probe_sim_core probe_io test_common)
target_compile_definitions(test_calibration PRIVATE
  PROBE_CALIB_BIN="$<TARGET_FILE:probe-calib>"
  PROBE_SIM_BIN="$<TARGET_FILE:probe-sim>"
  PROBE_CALIB_DIR="${CMAKE_SOURCE_DIR}/tools/probe-calib"
  PROBE_CALIB_V1_BLOB="${CMAKE_SOURCE_DIR}/tests/data/calibration/sim_probe_calib_v1.bin")
add_dependencies(test_calibration probe-calib probe-sim)
