# The field65 well path: the two-level ANFIS filter
# (fusion/wellpath_anfis*, thesis §5.2.1-5.2.3) and probe-eval's "wellpath"
# scores on field65 seeds 9001-9005 (never trained on).
probe_test(test_wellpath_anfis
  SOURCES test_wellpath_anfis.cpp
  LIBS fusion)

probe_test(test_wellpath_field65
  SOURCES test_field65.cpp
  LIBS probe_eval_core probe_sim_core test_common)

# Held-out field paths in a gap of the local models' training headings
# (tests/data/wellpath/field65_heading120.toml, field65_turn60.toml): the
# local level stands down there.
probe_test(test_wellpath_heldout
  SOURCES test_heldout.cpp
  LIBS probe_eval_core probe_sim_core test_common)
target_compile_definitions(test_wellpath_heldout PRIVATE PROBE_REPO_DIR="${CMAKE_SOURCE_DIR}")
