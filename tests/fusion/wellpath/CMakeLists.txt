# Well path (fusion/wellpath), survey QC (fusion/survey_qc) and the
# probe-wellpath tool, on the public reference wells in tests/data/wells
# (with their README and sources); the tool is run as a binary.
set(PROBE_WELLS_DIR "${CMAKE_SOURCE_DIR}/tests/data/wells")
probe_test(test_wellpath
  SOURCES test_steps.cpp test_asc.cpp test_qc.cpp test_reference_wells.cpp test_cli.cpp
  LIBS fusion probe_wellpath_csv test_common)
target_compile_definitions(test_wellpath PRIVATE
  PROBE_WELLS_DIR="${PROBE_WELLS_DIR}"
  PROBE_WELLPATH_BIN="$<TARGET_FILE:probe-wellpath>")
add_dependencies(test_wellpath probe-wellpath)

# The survey reader on files that are not surveys: a file without newlines,
# a line over the limit, an overlong cell (F6).
probe_test(test_wellpath_bounded SOURCES test_bounded_input.cpp LIBS probe_wellpath_csv test_common)
