# probe-surface, run as a binary on a recorded byte stream (file) and on a pty.
probe_test(test_probe_surface
  SOURCES test_probe_surface.cpp
  LIBS comms_rs485 util test_common)
target_compile_definitions(test_probe_surface PRIVATE
  PROBE_SURFACE_BIN="$<TARGET_FILE:probe-surface>")
add_dependencies(test_probe_surface probe-surface)

# The --send command line (text → command), without the binary.
probe_test(test_probe_surface_cmd
  SOURCES test_command_text.cpp
  LIBS probe_surface_cmd comms_rs485)

# --in on a regular file with no frame in its first MiB (F6).
probe_test(test_probe_surface_bounded SOURCES test_bounded_input.cpp LIBS test_common)
target_compile_definitions(test_probe_surface_bounded PRIVATE PROBE_SURFACE_BIN="$<TARGET_FILE:probe-surface>")
add_dependencies(test_probe_surface_bounded probe-surface)
