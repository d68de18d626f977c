# comms_modbus: Modbus RTU slave (CRC-16/MODBUS, 3.5-character framing,
# FC 03/04/06/08/16, exceptions) and the probe's register map. Probe path
# (host and Cortex-M4F): fixed buffers, no heap, no exceptions.
probe_path_library(comms_modbus
  src/rtu_framer.cpp
  src/slave.cpp
  src/probe_registers.cpp)
target_include_directories(comms_modbus PUBLIC include)
# comms/crc16.hpp: the bitwise CRC-16 routine both links use.
target_link_libraries(comms_modbus PUBLIC comms_rs485)
