# probe-trace: dump and summarise SPI trace files (DESIGN.md §6).
add_executable(probe-trace main.cpp)
probe_target(probe-trace)
target_link_libraries(probe-trace PRIVATE hal_trace CLI11::CLI11)
