# firmware::SurfaceLink (the probe's end of the RS485 link) against a fake
# serial port: schedule, TX-queue drops, commands, RX garbage.
probe_test(test_firmware_link
  SOURCES test_surface_link.cpp
  LIBS firmware comms_rs485)

# set-d, set-reference, the radii (rho_a_m, rho_b_m) and set-mounting applied
# to a running ProbeLoop on the simulated board.
probe_test(test_apply_settings SOURCES test_apply_settings.cpp LIBS probe_fw_host comms_rs485 test_common)
