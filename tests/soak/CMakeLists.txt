# Soak: the whole firmware on the simulated board (chips -> drivers
# -> ProbeLoop -> SurfaceLink into a counting port) on a looped case1 pass:
# no NaN/Inf, covariances SPD, counters consistent, memory flat; and the
# same with every chip fault played at random (fault_soak): no valid angle
# far off the truth, no hang, faults reported.
add_library(soak_harness STATIC kit.cpp soak.cpp fault_schedule.cpp fault_soak.cpp looping_source.cpp)
probe_target(soak_harness)
target_link_libraries(soak_harness PUBLIC probe_fw_host probe_sim_core probe_eval_core comms_rs485 GTest::gtest)

# 30 minutes simulated (CI), healthy and with faults.
probe_test(test_soak SOURCES test_soak.cpp LIBS soak_harness)

# 24 hours simulated (17.7 million ticks), healthy and with faults: label "long".
add_executable(test_soak_long test_soak_long.cpp)
probe_target(test_soak_long)
target_link_libraries(test_soak_long PRIVATE soak_harness GTest::gtest GTest::gtest_main)
probe_test_tmpdir(env test_soak_long)
gtest_discover_tests(test_soak_long DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 3600 LABELS long ENVIRONMENT "${env}")
