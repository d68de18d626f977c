# HIL over a simulated RS485 line (ctest label "hil"): probe-fw and
# probe-surface on the two ends of a pty pair (socat), and through
# hil-fault-relay, a noisy line of two pty pairs. See test_hil.cpp.
add_executable(hil-fault-relay fault_relay.cpp)
probe_target(hil-fault-relay)
target_link_libraries(hil-fault-relay PRIVATE util)

add_executable(test_hil test_hil.cpp)
probe_target(test_hil)
target_link_libraries(test_hil PRIVATE comms_rs485 test_common GTest::gtest GTest::gtest_main)
target_compile_definitions(test_hil PRIVATE
  PROBE_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
  HIL_RELAY_BIN="$<TARGET_FILE:hil-fault-relay>")
add_dependencies(test_hil hil-fault-relay probe-fw probe-surface probe-sim)
# Each test bounds its own processes; ctest's timeout is the backstop.
probe_test_tmpdir(env test_hil)
gtest_discover_tests(test_hil DISCOVERY_TIMEOUT 60 PROPERTIES LABELS hil TIMEOUT 150 ENVIRONMENT "${env}")
