# probe_io: sample/truth CSV files and other host-side file formats.
# Any CSV may be gzip-compressed (DESIGN.md §5): zlib reads it.
find_package(ZLIB REQUIRED)
add_library(probe_io STATIC csv.cpp output_file.cpp number_text.cpp)
probe_target(probe_io)
target_include_directories(probe_io PUBLIC include)
target_link_libraries(probe_io PRIVATE ZLIB::ZLIB)

# probe_sample_pack: the sample CSV as a binary sample pack for the Cortex-M4
# image (format and reader in hal/sim/sample_pack.hpp): packer, file reader.
add_library(probe_sample_pack STATIC sample_pack.cpp)
probe_target(probe_sample_pack)
target_include_directories(probe_sample_pack PUBLIC include)
target_link_libraries(probe_sample_pack PUBLIC probe_io hal_sim)

# probe_settings: settings files (TOML) onto firmware::LoopSettings, for
# probe-eval, probe-fw and the board's probe.toml [settings] (probe/settings_toml.hpp).
find_package(tomlplusplus REQUIRED)
add_library(probe_settings STATIC settings_toml.cpp)
probe_target(probe_settings)
target_include_directories(probe_settings PUBLIC include)
target_link_libraries(probe_settings PUBLIC firmware PRIVATE tomlplusplus::tomlplusplus)

# probe_calib_file: a calibration blob file named on a command line, checked
# whole (probe/calib_file.hpp): probe-fw, probe-eval, probe-calib show.
add_library(probe_calib_file STATIC calib_file.cpp)
probe_target(probe_calib_file)
target_include_directories(probe_calib_file PUBLIC include)
target_link_libraries(probe_calib_file PUBLIC fusion)
