# comms/rs485: COBS, CRC, frames, receiver resync, messages, commands,
# bandwidth budget, TX queue.
probe_test(test_comms
  SOURCES test_cobs.cpp test_frame.cpp test_messages.cpp test_commands.cpp
          test_bandwidth.cpp test_tx_queue.cpp
  LIBS comms_rs485)
