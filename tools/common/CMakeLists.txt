# probe_settings: settings files (TOML) onto firmware::LoopSettings, for
# probe-eval, probe-fw and the board's probe.toml [settings] (probe/settings_toml.hpp).
find_package(tomlplusplus REQUIRED)
add_library(probe_settings STATIC settings_toml.cpp)
probe_target(probe_settings)
target_include_directories(probe_settings PUBLIC include)
target_link_libraries(probe_settings PUBLIC firmware PRIVATE tomlplusplus::tomlplusplus)
