# hal_sim: simulated clock, SPI bus, lines and the register-level ADIS16448.
probe_path_library(hal_sim
  adis16448_sim.cpp
  sim_bus.cpp
  lines.cpp
  builtin_source.cpp)
target_include_directories(hal_sim PUBLIC include)
target_link_libraries(hal_sim PUBLIC hal adis16448_regs)
