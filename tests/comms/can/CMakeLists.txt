# CAN tool bus: comms/can's message set, hal/sim's multicast bus, probe-can's
# formats (test_can); probe-fw on the simulated bus with probe-can as the
# second process (test_can_hil). probe-can's argument checks: tests/tools/probe-can.
probe_test(test_can
  SOURCES test_tool_bus.cpp test_sim_bus.cpp test_format.cpp
  LIBS comms_can hal_sim_can probe_can_format test_common)

add_executable(test_can_hil test_hil.cpp)
probe_target(test_can_hil)
target_link_libraries(test_can_hil PRIVATE comms_can probe_can_format test_common GTest::gtest GTest::gtest_main)
target_compile_definitions(test_can_hil PRIVATE
  PROBE_FW_BIN="$<TARGET_FILE:probe-fw>" PROBE_SIM_BIN="$<TARGET_FILE:probe-sim>"
  PROBE_CAN_BIN="$<TARGET_FILE:probe-can>")
add_dependencies(test_can_hil probe-fw probe-sim probe-can)
probe_test_tmpdir(env test_can_hil)
gtest_discover_tests(test_can_hil DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS hil ENVIRONMENT "${env}")
