# probe-m4.elf: the Cortex-M4F image, and its qemu test (ctest --preset cortex-m4).
# Stack: 12 KiB. The painted high-water mark with the whole loop (driver,
# calibration, sources, SLF, SL-KF) is 4.3 KiB (scripts/bench.sh); 12 KiB
# keeps ~3x headroom and brings static RAM (stack + .data + .bss, 9 KiB) to
# ~21 KiB, inside issue 8's 32 KiB. Re-measure when a stage joins the loop.
cortexm_add_image(probe-m4.elf
  STACK_SIZE 0x3000
  SOURCES main.cpp
  LIBRARIES firmware hal_sim hal adis16448_regs)
cortexm_add_qemu_test(NAME probe-m4 IMAGE probe-m4.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/expected_output.txt
  EXIT_CODE 0 TIMEOUT 60 ICOUNT 0)
