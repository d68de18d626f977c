# comms_can: the CAN tool bus message set (telemetry subset, status,
# commands, replies as classic CAN frames). Probe path (host and Cortex-M4F).
probe_path_library(comms_can src/tool_bus.cpp)
target_include_directories(comms_can PUBLIC include)
target_link_libraries(comms_can PUBLIC hal)
