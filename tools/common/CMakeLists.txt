# probe_settings: settings files (TOML) onto firmware::LoopSettings, for
# probe-eval, probe-fw and the board's probe.toml [settings] (probe/settings_toml.hpp).
find_package(tomlplusplus REQUIRED)
add_library(probe_settings STATIC settings_toml.cpp)
probe_target(probe_settings)
target_include_directories(probe_settings PUBLIC include)
target_link_libraries(probe_settings PUBLIC firmware probe_io PRIVATE hal_linux_toml)

# probe_cli: the tools' numeric option checks (probe/cli_number.hpp,
# header-only, on host/io's probe/number_text.hpp).
add_library(probe_cli INTERFACE)
target_include_directories(probe_cli INTERFACE include)
target_link_libraries(probe_cli INTERFACE probe_io CLI11::CLI11)
