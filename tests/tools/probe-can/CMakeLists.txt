# probe-can's argument checks (no bus needed).
probe_test(test_probe_can_cli SOURCES test_cli.cpp LIBS test_common)
target_compile_definitions(test_probe_can_cli PRIVATE PROBE_CAN_BIN="$<TARGET_FILE:probe-can>")
add_dependencies(test_probe_can_cli probe-can)
