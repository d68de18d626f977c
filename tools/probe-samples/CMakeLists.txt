# probe-samples: sample CSV -> sample pack for the Cortex-M4 image, and a
# checked summary of a pack.
add_executable(probe-samples main.cpp)
probe_target(probe-samples)
target_link_libraries(probe-samples PRIVATE probe_sample_pack CLI11::CLI11)
