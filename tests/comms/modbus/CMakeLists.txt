# comms/modbus: CRC, 3.5-character framing, the slave's function codes and
# exceptions, the register map (test_modbus); real peers, libmodbus as master
# and mbpoll, against a running probe-fw over a socat pty pair
# (test_modbus_peers; skipped with a message when socat/mbpoll are missing).
probe_test(test_modbus
  SOURCES test_framing.cpp test_slave.cpp test_probe_values.cpp
  LIBS comms_modbus probe_fw_links)

find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBMODBUS IMPORTED_TARGET libmodbus)
if(LIBMODBUS_FOUND)
  add_executable(test_modbus_peers test_peers.cpp)
  probe_target(test_modbus_peers)
  target_link_libraries(test_modbus_peers PRIVATE PkgConfig::LIBMODBUS comms_modbus probe_io test_common
    GTest::gtest GTest::gtest_main)
  target_compile_definitions(test_modbus_peers PRIVATE
    PROBE_FW_BIN="$<TARGET_FILE:probe-fw>" PROBE_SIM_BIN="$<TARGET_FILE:probe-sim>")
  add_dependencies(test_modbus_peers probe-fw probe-sim)
  probe_test_tmpdir(env test_modbus_peers)
  gtest_discover_tests(test_modbus_peers DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS hil ENVIRONMENT "${env}")
else()
  message(STATUS "libmodbus not found: test_modbus_peers not built (scripts/setup.sh installs libmodbus-dev)")
endif()
