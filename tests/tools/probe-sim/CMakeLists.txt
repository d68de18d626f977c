# Tests of the probe-sim physics, error model, disturbances and scenario files.
probe_test(test_probe_sim
  SOURCES
    test_physics.cpp
    test_noise.cpp
    test_disturbances.cpp
    test_scenarios.cpp
    test_tool.cpp
  LIBS probe_sim_core test_common)

# The scenario families' draws: deterministic, in range, valid (120 seeds each, ~10 s).
probe_test(test_probe_sim_family SOURCES test_family.cpp LIBS probe_sim_core)

# The round trip: every built-in scenario through the simulated chip and
# the driver stays within one LSB.
probe_test(test_probe_sim_chip SOURCES test_chip_round_trip.cpp LIBS probe_sim_core probe_fw_host)

# probe-sim run as a binary: its output files.
probe_test(test_probe_sim_cli SOURCES test_probe_sim_cli.cpp LIBS test_common)
target_compile_definitions(test_probe_sim_cli PRIVATE PROBE_SIM_BIN="$<TARGET_FILE:probe-sim>")
add_dependencies(test_probe_sim_cli probe-sim)

# The scenario loader and probe-sim on files that are not scenarios: a file
# without newlines, a line or a file over the limits (F6).
probe_test(test_probe_sim_bounded SOURCES test_bounded_input.cpp LIBS probe_sim_core test_common)
target_compile_definitions(test_probe_sim_bounded PRIVATE PROBE_SIM_BIN="$<TARGET_FILE:probe-sim>")
add_dependencies(test_probe_sim_bounded probe-sim)
