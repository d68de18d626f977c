find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)
probe_test(test_eval SOURCES test_eval_cli.cpp LIBS probe_io test_common nlohmann_json::nlohmann_json ZLIB::ZLIB)
target_compile_definitions(test_eval PRIVATE PROBE_EVAL_BIN="$<TARGET_FILE:probe-eval>"
                                             PROBE_SIM_BIN="$<TARGET_FILE:probe-sim>"
  PROBE_SIM_CALIB="${PROJECT_SOURCE_DIR}/tools/probe-calib/sim_probe_calib.bin")
add_dependencies(test_eval probe-eval probe-sim)

# The accuracy claims through the whole chain (seeds 9001-9006).
probe_test(test_eval_case1 SOURCES test_eval_case1.cpp LIBS probe_eval_core probe_sim_core)

# probe-eval's scoring on hand-made estimates and truth (no firmware run).
probe_test(test_eval_scoring SOURCES test_eval_scoring.cpp LIBS probe_eval_core test_common nlohmann_json::nlohmann_json)

# probe-eval's JSON on the scenarios the READMEs quote, against tests/golden/probe-eval/.
probe_test(test_eval_golden SOURCES test_eval_golden.cpp LIBS probe_eval_core probe_sim_core test_common nlohmann_json::nlohmann_json)
target_compile_definitions(test_eval_golden PRIVATE PROBE_REPO_DIR="${CMAKE_SOURCE_DIR}")

# case1 on another arm (tests/tools/probe-eval/data/case1_long_arm.toml): the geometry setting, held-out seeds 7101-7103.
probe_test(test_eval_geometry SOURCES test_eval_geometry.cpp LIBS probe_eval_core probe_sim_core)
target_compile_definitions(test_eval_geometry PRIVATE PROBE_REPO_DIR="${CMAKE_SOURCE_DIR}")

# The held-out scenario families through probe-eval, against tests/golden/families/ (first seed of each).
probe_test(test_family_golden SOURCES test_family_golden.cpp LIBS probe_sim_core test_common nlohmann_json::nlohmann_json)
target_compile_definitions(test_family_golden PRIVATE PROBE_REPO_DIR="${CMAKE_SOURCE_DIR}" PROBE_EVAL_BIN="$<TARGET_FILE:probe-eval>")
add_dependencies(test_family_golden probe-eval)
