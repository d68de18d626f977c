# Well path (fusion/wellpath), survey QC (fusion/survey_qc) and the
# probe-wellpath tool. The reference data lives outside the clone, in
# ../shared/reference/wells beside it (as on CI); the tool is run as a binary.
get_filename_component(PROBE_WELLS_DIR "${CMAKE_SOURCE_DIR}/../shared/reference/wells" ABSOLUTE)
probe_test(test_wellpath
  SOURCES test_steps.cpp test_asc.cpp test_qc.cpp test_reference_wells.cpp test_cli.cpp
  LIBS fusion probe_wellpath_csv)
target_compile_definitions(test_wellpath PRIVATE
  PROBE_WELLS_DIR="${PROBE_WELLS_DIR}"
  PROBE_WELLPATH_BIN="$<TARGET_FILE:probe-wellpath>")
add_dependencies(test_wellpath probe-wellpath)
