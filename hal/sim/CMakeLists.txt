# hal_sim: simulated clock, SPI bus, lines, the register-level ADIS16448 and
# its sample sources (built-in, sample pack).
probe_path_library(hal_sim
  adis16448_sim.cpp
  sim_bus.cpp
  lines.cpp
  builtin_source.cpp
  sample_pack.cpp)
target_include_directories(hal_sim PUBLIC include)
target_link_libraries(hal_sim PUBLIC hal adis16448_regs PRIVATE mathf)

# hal_sim_can: the simulated CAN bus (struct can_frame over UDP multicast on
# 127.0.0.1, shared by processes). Host only: sockets.
if(PROBE_HOST)
  add_library(hal_sim_can STATIC can_multicast.cpp)
  probe_target(hal_sim_can)
  target_include_directories(hal_sim_can PUBLIC include)
  target_link_libraries(hal_sim_can PUBLIC hal)
endif()
