# probe-surface: decodes the RS485 up-link at the surface (DESIGN.md §6, contract):
# live view, telemetry/survey CSV, WITS Level 0 record 07.
add_executable(probe-surface main.cpp)
probe_target(probe-surface)
target_link_libraries(probe-surface PRIVATE comms_rs485 fusion CLI11::CLI11)
