# Lab-scale position (fusion/position*, fusion/dadkf*) and probe-eval's
# position_rms_m: unit tests, block-vs-dense, long-run covariance, no-NaN, and
# scenario accuracy on case1/case2 (seeds 9001-9005) against Tables 5.1.1/5.1.2.
probe_test(test_position
  SOURCES
    test_polar.cpp
    test_dadkf.cpp
    dadkf_reference.cpp
    test_survey.cpp
  LIBS fusion probe_sim_core)

probe_test(test_position_scenarios
  SOURCES test_scenarios.cpp
  LIBS probe_eval_core probe_sim_core)

# The 24-hour covariance run (17.7 million ticks): label "long".
add_executable(test_position_long test_long.cpp)
probe_target(test_position_long)
target_link_libraries(test_position_long PRIVATE fusion probe_sim_core GTest::gtest GTest::gtest_main)
probe_test_tmpdir(env test_position_long)
gtest_discover_tests(test_position_long DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 3600 LABELS long ENVIRONMENT "${env}")
