# The full-attitude filter and the tool fusion (fusion/ahrs*), on synthetic
# motion with exact truth: any attitude, rotation about the tool axis,
# disturbances, bad input.
probe_test(test_ahrs
  SOURCES test_ahrs.cpp
  LIBS fusion)

# The tool attitude through the whole chain, against tests/golden/ahrs/chain.json.
find_package(nlohmann_json 3 REQUIRED)
probe_test(test_ahrs_chain
  SOURCES test_ahrs_chain.cpp
  LIBS probe_fw_host probe_io probe_sim_core nlohmann_json::nlohmann_json)
target_compile_definitions(test_ahrs_chain PRIVATE PROBE_REPO_DIR="${CMAKE_SOURCE_DIR}")
