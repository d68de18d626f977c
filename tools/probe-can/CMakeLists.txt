# probe-can: dump the CAN tool bus in candump's format, send command frames
# (the simulated multicast bus or SocketCAN).
add_library(probe_can_format STATIC format.cpp)
probe_target(probe_can_format)
target_include_directories(probe_can_format PUBLIC include)
target_link_libraries(probe_can_format PUBLIC hal)

add_executable(probe-can main.cpp)
probe_target(probe-can)
target_link_libraries(probe-can PRIVATE probe_can_format comms_can hal_sim_can hal_linux probe_io probe_cli CLI11::CLI11)
