# probe-surface: decodes the RS485 up-link at the surface (DESIGN.md §6, contract):
# live view, telemetry/survey CSV, WITS Level 0 record 07.
# probe_surface_cmd: the human command line of --send (also unit-tested).
add_library(probe_surface_cmd STATIC command_text.cpp)
probe_target(probe_surface_cmd)
target_include_directories(probe_surface_cmd PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(probe_surface_cmd PUBLIC comms_rs485 PRIVATE probe_io)

add_executable(probe-surface main.cpp)
probe_target(probe-surface)
target_link_libraries(probe-surface PRIVATE probe_surface_cmd comms_rs485 fusion probe_io probe_cli CLI11::CLI11)
