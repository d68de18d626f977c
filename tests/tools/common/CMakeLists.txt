# The settings files (tools/common probe/settings_toml.hpp): every key family
# onto its LoopSettings field, the error lines, --set after the file, the
# board's probe.toml [settings], and an ablation through probe-eval --set
# against the same field set in LoopSettings directly.
probe_test(test_settings SOURCES test_settings.cpp test_board_settings.cpp test_settings_eval.cpp
  LIBS probe_settings hal_linux probe_eval_core probe_sim_core probe_fw_host test_common)
target_compile_definitions(test_settings PRIVATE PROBE_EVAL_BIN="$<TARGET_FILE:probe-eval>"
  PROBE_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/hal/linux/probe.example.toml")
add_dependencies(test_settings probe-eval)
