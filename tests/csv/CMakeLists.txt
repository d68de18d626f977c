# The sample and truth CSV readers and writers (host/io, DESIGN.md §5):
# the tool-file form, unknown positions, bad cells, gzip-compressed files.
find_package(ZLIB REQUIRED)
probe_test(test_csv SOURCES test_csv.cpp LIBS probe_io test_common ZLIB::ZLIB)
