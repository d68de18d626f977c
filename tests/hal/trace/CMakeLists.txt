# Trace format, recording decorators, replay, and the probe-trace tool.
probe_test(test_trace
  SOURCES test_format.cpp test_recorder.cpp test_replay.cpp test_replay_inputs.cpp test_dump.cpp
  LIBS hal_trace test_common)
# The dump tests run the real binary: its path is baked in, and it must be
# built before the tests run.
target_compile_definitions(test_trace PRIVATE PROBE_TRACE_BIN="$<TARGET_FILE:probe-trace>")
add_dependencies(test_trace probe-trace)
