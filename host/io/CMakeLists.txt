# probe_io: sample/truth CSV files and other host-side file formats.
# Any CSV may be gzip-compressed (DESIGN.md §5): zlib reads it.
find_package(ZLIB REQUIRED)
add_library(probe_io STATIC csv.cpp line_source.cpp output_file.cpp number_text.cpp)
probe_target(probe_io)
target_include_directories(probe_io PUBLIC include)
target_link_libraries(probe_io PRIVATE ZLIB::ZLIB)

# probe_sample_pack: the sample CSV as a binary sample pack for the Cortex-M4
# image (format and reader in hal/sim/sample_pack.hpp): packer, file reader.
add_library(probe_sample_pack STATIC sample_pack.cpp)
probe_target(probe_sample_pack)
target_include_directories(probe_sample_pack PUBLIC include)
target_link_libraries(probe_sample_pack PUBLIC probe_io hal_sim)

# probe_calib_file: a calibration blob file named on a command line, checked
# whole (probe/calib_file.hpp): probe-fw, probe-eval, probe-calib show.
add_library(probe_calib_file STATIC calib_file.cpp)
probe_target(probe_calib_file)
target_include_directories(probe_calib_file PUBLIC include)
target_link_libraries(probe_calib_file PUBLIC fusion)
