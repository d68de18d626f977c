# probe-fw as a user runs it (the binary): one-line errors, exit codes,
# outputs, configs and calibrations (test_probe_fw_cli).
add_executable(test_probe_fw_cli test_probe_fw_cli.cpp)
probe_target(test_probe_fw_cli)
target_link_libraries(test_probe_fw_cli PRIVATE probe_io hal_trace test_common GTest::gtest GTest::gtest_main)
target_compile_definitions(test_probe_fw_cli PRIVATE PROBE_FW_BIN="$<TARGET_FILE:probe-fw>"
  PROBE_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/hal/linux/probe.example.toml"
  PROBE_SIM_CALIB="${PROJECT_SOURCE_DIR}/tools/probe-calib/sim_probe_calib.bin")
add_dependencies(test_probe_fw_cli probe-fw)
probe_test_tmpdir(env test_probe_fw_cli)
gtest_discover_tests(test_probe_fw_cli DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 ENVIRONMENT "${env}")

# probe-fw's link options, run as a binary.
add_executable(test_probe_fw_link_cli test_probe_fw_link_cli.cpp)
probe_target(test_probe_fw_link_cli)
target_link_libraries(test_probe_fw_link_cli PRIVATE comms_rs485 probe_io test_common GTest::gtest GTest::gtest_main)
target_compile_definitions(test_probe_fw_link_cli PRIVATE PROBE_FW_BIN="$<TARGET_FILE:probe-fw>")
add_dependencies(test_probe_fw_link_cli probe-fw)
probe_test_tmpdir(env test_probe_fw_link_cli)
gtest_discover_tests(test_probe_fw_link_cli DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 ENVIRONMENT "${env}")
