# tools/plots: probe-plot (gnuplot script) and its C++ helper probe-plot-prep.
add_executable(probe-plot-prep plot_prep.cpp)
probe_target(probe-plot-prep)
target_link_libraries(probe-plot-prep PRIVATE probe_sim_core probe_io CLI11::CLI11)

# The script goes beside the binaries (build bin/), executable.
configure_file(probe-plot.in ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/probe-plot @ONLY
  FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
add_custom_target(probe-plot ALL DEPENDS probe-plot-prep)
configure_file(probe-plot-eval.in ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/probe-plot-eval @ONLY
  FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
install(PROGRAMS ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/probe-plot DESTINATION bin)
install(TARGETS probe-plot-prep RUNTIME DESTINATION bin)
