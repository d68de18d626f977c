# probe-sim: rig and field-cart simulator. probe_sim_core is the
# physics + error model library (also used by the tests and tools/plots).
find_package(tomlplusplus REQUIRED)

add_library(probe_sim_core STATIC
  src/attitude.cpp
  src/family.cpp
  src/imu_model.cpp
  src/kinematics.cpp
  src/magnet.cpp
  src/noise.cpp
  src/profile.cpp
  src/rng.cpp
  src/scenario.cpp
  src/shock.cpp
  src/simulator.cpp
  src/tool_motion.cpp
  src/trace_sink.cpp)
probe_target(probe_sim_core)
target_include_directories(probe_sim_core PUBLIC include)
target_link_libraries(probe_sim_core PUBLIC probe_io PRIVATE tomlplusplus::tomlplusplus probe_fw_host)
target_compile_definitions(probe_sim_core PRIVATE
  PROBE_SIM_SOURCE_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenarios")

add_executable(probe-sim main.cpp)
probe_target(probe-sim)
target_link_libraries(probe-sim PRIVATE probe_sim_core probe_io CLI11::CLI11)

install(TARGETS probe-sim RUNTIME DESTINATION bin)
install(DIRECTORY scenarios/ DESTINATION share/probe-sim/scenarios FILES_MATCHING PATTERN "*.toml")
