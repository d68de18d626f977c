# The 204.8 Hz loop (firmware/probe_loop) on the simulated board: sample CSV
# through chip and driver to output rows, degraded units, record and replay
# (test_firmware); faults through the whole loop (test_firmware_faults).
probe_test(test_firmware SOURCES test_round_trip.cpp test_degrade.cpp test_record_replay.cpp
  LIBS probe_fw_host probe_fw_link hal_trace comms_rs485 test_common)
probe_test(test_firmware_faults SOURCES test_faults.cpp
  LIBS probe_fw_host probe_fw_link probe_sim_core comms_rs485 test_common)
