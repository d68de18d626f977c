# probe-m4.elf: the Cortex-M4F image, and its qemu test (ctest --preset cortex-m4).
# Stack: 12 KiB. The painted high-water mark with the whole loop (driver,
# calibration, sources, SLF, SL-KF) is 4.3 KiB (scripts/bench.sh); 12 KiB
# keeps ~3x headroom and brings static RAM (stack + .data + .bss, 9 KiB) to
# ~21 KiB, inside issue 8's 32 KiB. Re-measure when a stage joins the loop.
cortexm_add_image(probe-m4.elf
  STACK_SIZE 0x3000
  SOURCES main.cpp mission.cpp
  LIBRARIES firmware hal_sim hal adis16448_regs)
cortexm_add_qemu_test(NAME probe-m4 IMAGE probe-m4.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/expected_output.txt
  EXIT_CODE 0 TIMEOUT 60 ICOUNT 0 SERIAL_FILE)

# The image against the host build on 60 s of case1 (host_compare.sh): needs
# the host preset's tools (scripts/test.sh builds it first); skipped without.
set(PROBE_HOST_BIN_DIR "${PROJECT_SOURCE_DIR}/build/host/bin" CACHE PATH
    "host tools (probe-sim, probe-samples, probe-fw, probe-surface) for probe-m4.host-compare")
find_program(PROBE_QEMU_ARM qemu-system-arm)
if(PROBE_QEMU_ARM)
  add_test(NAME probe-m4.host-compare
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/host_compare.sh $<TARGET_FILE:probe-m4.elf> ${PROBE_HOST_BIN_DIR}
            ${PROJECT_SOURCE_DIR}/tools/probe-calib/sim_probe_calib.bin ${CMAKE_CURRENT_BINARY_DIR}/host_compare)
  set_tests_properties(probe-m4.host-compare PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()
