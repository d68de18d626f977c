# probe-wellpath: survey stations in, well path out (DESIGN.md §6, contract).
# The survey CSV reader/writer is a library of its own so that tests (and a
# fuzz target, tests/fuzz/fuzz_survey_csv.cpp) can drive it without the command line.
add_library(probe_wellpath_csv STATIC survey_csv.cpp)
probe_target(probe_wellpath_csv)
target_include_directories(probe_wellpath_csv PUBLIC include)
target_link_libraries(probe_wellpath_csv PUBLIC fusion probe_io)

add_executable(probe-wellpath main.cpp)
probe_target(probe-wellpath)
target_link_libraries(probe-wellpath PRIVATE probe_wellpath_csv fusion probe_io CLI11::CLI11)
