# firmware::CalibrationSlots (the MCU's two-slot calibration store) on a
# region in memory that can cut a write at any byte.
probe_test(test_calibration_slots SOURCES test_calibration_slots.cpp LIBS firmware hal_sim)
