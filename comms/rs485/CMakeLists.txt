# comms_rs485: surface-link framing (COBS + CRC-16), message set, command
# parser, bandwidth budget, bounded TX queue. Probe path (host and Cortex-M4F).
probe_path_library(comms_rs485
  src/cobs.cpp
  src/frame.cpp
  src/messages.cpp
  src/commands.cpp
  src/bandwidth.cpp)
target_include_directories(comms_rs485 PUBLIC include)
# hal/status.hpp only (TxQueue::drain talks to hal::SerialPort-like ports).
target_link_libraries(comms_rs485 PUBLIC hal)
