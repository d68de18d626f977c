# probe-m4.elf: the Cortex-M4F image, and its qemu test (ctest --preset cortex-m4).
cortexm_add_image(probe-m4.elf
  SOURCES main.cpp
  LIBRARIES firmware hal_sim hal adis16448_regs)
cortexm_add_qemu_test(NAME probe-m4 IMAGE probe-m4.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/expected_output.txt
  EXIT_CODE 0 TIMEOUT 60 ICOUNT 0)
