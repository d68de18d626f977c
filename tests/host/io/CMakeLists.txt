# The sample and truth CSV readers and writers (host/io, DESIGN.md §5):
# the tool-file form, unknown positions, bad cells, gzip-compressed files.
find_package(ZLIB REQUIRED)
probe_test(test_csv SOURCES test_csv.cpp LIBS probe_io test_common ZLIB::ZLIB)

# The sample pack (hal/sim/sample_pack.hpp, host/io's packer) against the
# CSV path it must reproduce (fw_host::CsvSampleSource), and probe-samples.
probe_test(test_sample_pack
  SOURCES test_sample_pack.cpp test_end_to_end.cpp test_probe_samples_cli.cpp
  LIBS probe_sample_pack probe_fw_host adis16448 test_common)
# The CLI tests run the real binary: its path is baked in, and it must be
# built before the tests run.
target_compile_definitions(test_sample_pack PRIVATE PROBE_SAMPLES_BIN="$<TARGET_FILE:probe-samples>")
add_dependencies(test_sample_pack probe-samples)
