# Tests of the probe-sim physics, error model, disturbances and scenario files.
probe_test(test_probe_sim
  SOURCES
    test_physics.cpp
    test_noise.cpp
    test_disturbances.cpp
    test_scenarios.cpp
    test_tool.cpp
  LIBS probe_sim_core)

# The round trip: every built-in scenario through the simulated chip and
# the driver stays within one LSB.
probe_test(test_probe_sim_chip SOURCES test_chip_round_trip.cpp LIBS probe_sim_core probe_fw_host)
