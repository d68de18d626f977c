# Tests of the simulated backend (hal/sim): chip model, bus, lines, source.
probe_test(test_hal_sim
  SOURCES adis16448_sim_test.cpp bus_lines_test.cpp builtin_source_test.cpp
  LIBS hal_sim)
