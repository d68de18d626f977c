# firmware::SurfaceLink (the probe's end of the RS485 link) against a fake
# serial port: schedule, TX-queue drops, commands, RX garbage.
probe_test(test_firmware_link
  SOURCES test_surface_link.cpp
  LIBS firmware comms_rs485)

# probe-fw's link options, run as a binary.
add_executable(test_probe_fw_link_cli test_probe_fw_link_cli.cpp)
probe_target(test_probe_fw_link_cli)
target_link_libraries(test_probe_fw_link_cli PRIVATE comms_rs485 probe_io test_common GTest::gtest GTest::gtest_main)
target_compile_definitions(test_probe_fw_link_cli PRIVATE PROBE_FW_BIN="$<TARGET_FILE:probe-fw>")
add_dependencies(test_probe_fw_link_cli probe-fw)
probe_test_tmpdir(env test_probe_fw_link_cli)
gtest_discover_tests(test_probe_fw_link_cli DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 ENVIRONMENT "${env}")

# set-d / set-reference applied to a running ProbeLoop on the simulated board.
probe_test(test_apply_settings SOURCES test_apply_settings.cpp LIBS probe_fw_host comms_rs485 test_common)
