# probe-eval: the yardstick (DESIGN.md §6). probe_eval_core is shared with the tests.
find_package(nlohmann_json 3 REQUIRED)
add_library(probe_eval_core STATIC eval.cpp training_export.cpp position_eval.cpp wellpath_eval.cpp)
probe_target(probe_eval_core)
target_include_directories(probe_eval_core PUBLIC include)
target_link_libraries(probe_eval_core PUBLIC probe_fw_host probe_io PRIVATE nlohmann_json::nlohmann_json)

add_executable(probe-eval main.cpp)
probe_target(probe-eval)
target_link_libraries(probe-eval PRIVATE probe_eval_core probe_sim_core probe_settings probe_cli CLI11::CLI11)
