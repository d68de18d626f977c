# probe_io: sample/truth CSV files and other host-side file formats.
add_library(probe_io STATIC csv.cpp)
probe_target(probe_io)
target_include_directories(probe_io PUBLIC include)
