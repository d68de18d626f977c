probe_test(test_firmware SOURCES test_round_trip.cpp test_degrade.cpp test_record_replay.cpp
  LIBS probe_fw_host probe_fw_link hal_trace comms_rs485 test_common)
probe_test(test_firmware_faults SOURCES test_faults.cpp
  LIBS probe_fw_host probe_fw_link probe_sim_core comms_rs485 test_common)
add_executable(test_probe_fw_cli test_probe_fw_cli.cpp)
probe_target(test_probe_fw_cli)
target_link_libraries(test_probe_fw_cli PRIVATE probe_io hal_trace test_common GTest::gtest GTest::gtest_main)
target_compile_definitions(test_probe_fw_cli PRIVATE PROBE_FW_BIN="$<TARGET_FILE:probe-fw>"
  PROBE_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/hal/linux/probe.example.toml"
  PROBE_SIM_CALIB="${PROJECT_SOURCE_DIR}/tools/probe-calib/sim_probe_calib.bin")
add_dependencies(test_probe_fw_cli probe-fw)
probe_test_tmpdir(env test_probe_fw_cli)
gtest_discover_tests(test_probe_fw_cli DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 ENVIRONMENT "${env}")
