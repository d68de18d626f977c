probe_test(test_eval SOURCES test_eval_cli.cpp LIBS probe_io test_common)
target_compile_definitions(test_eval PRIVATE PROBE_EVAL_BIN="$<TARGET_FILE:probe-eval>"
                                             PROBE_SIM_BIN="$<TARGET_FILE:probe-sim>")
add_dependencies(test_eval probe-eval probe-sim)

# Issue 4's accuracy claims through the whole chain (seeds 9001-9006).
probe_test(test_eval_case1 SOURCES test_eval_case1.cpp LIBS probe_eval_core probe_sim_core)
