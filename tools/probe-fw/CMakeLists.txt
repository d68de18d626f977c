# probe-fw: the firmware on the host.
add_executable(probe-fw main.cpp)
probe_target(probe-fw)
target_link_libraries(probe-fw PRIVATE probe_fw_board probe_fw_link probe_fw_links probe_fw_host hal_linux probe_settings probe_cli CLI11::CLI11)
target_compile_definitions(probe-fw PRIVATE PROBE_VERSION="${PROJECT_VERSION}")
