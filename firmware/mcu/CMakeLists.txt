# probe-m4.elf: the Cortex-M4F image, and its qemu test (ctest --preset cortex-m4).
# Stack: 12 KiB, checked by probe-m4.stack-static below (the static worst
# chain, also with the exception handlers nested on it, hal/cortexm/README.md
# "Static stack analysis"). Static RAM (stack + .data + .bss) has a 32 KiB
# budget, flash (.text + .data) 128 KiB on the probe's image
# (probe-m4-mps2.elf: the loop on real peripherals), checked by the .memory
# tests below. probe-m4.elf also carries what a probe does not: the two
# simulated ADIS16448s, the sample-pack reader and the semihosted files
# (13.5 KiB measured), so its flash budget is the probe's plus 16 KiB.
# scripts/bench.sh measures them and the painted high-water mark (current
# figures: bench/golden/m4.json). Re-measure when a stage joins the loop.
set(PROBE_M4_STACK_SIZE 0x3000)
set(PROBE_M4_FLASH_BUDGET 131072)
set(PROBE_M4_SIM_FLASH_BUDGET 147456)
set(PROBE_M4_RAM_BUDGET 32768)
cortexm_add_image(probe-m4.elf
  STACK_SIZE ${PROBE_M4_STACK_SIZE}
  SOURCES main.cpp mission.cpp errno.cpp
  LIBRARIES firmware hal_sim hal adis16448_regs)
add_test(NAME probe-m4.memory
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/memory_budget.sh ${CORTEXM_SIZE} $<TARGET_FILE:probe-m4.elf>
          ${PROBE_M4_SIM_FLASH_BUDGET} ${PROBE_M4_RAM_BUDGET})
set_tests_properties(probe-m4.memory PROPERTIES TIMEOUT 30)
cortexm_add_qemu_test(NAME probe-m4 IMAGE probe-m4.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/expected_output.txt
  EXIT_CODE 0 TIMEOUT 60 ICOUNT 0 SERIAL_FILE)

# The static worst case (scripts/stack-usage.sh, from the .ci call graphs the
# compiler writes with PROBE_STACK_USAGE): the chain from Reset_Handler, and
# that chain with the exception handlers nested on it (also counting the
# library functions' prologues), must fit the reserved stack.
if(PROBE_STACK_USAGE)
  add_test(NAME probe-m4.stack-static
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/stack-usage.sh ${CMAKE_BINARY_DIR}
            --elf $<TARGET_FILE:probe-m4.elf> --limit ${PROBE_M4_STACK_SIZE})
  set_tests_properties(probe-m4.stack-static PROPERTIES TIMEOUT 120 LABELS stack)
endif()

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
else()
  cortexm_missing_qemu_test(probe-m4.host-compare)
endif()

# The image's instructions a tick (total and per stage), flash and static
# RAM against bench/golden/m4.json and the budgets (budget_golden.sh;
# scripts/update-golden.sh rewrites the file).
if(PROBE_QEMU_ARM)
  add_test(NAME probe-m4.budget
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/budget_golden.sh ${CORTEXM_SIZE} $<TARGET_FILE:probe-m4.elf>
            ${PROBE_HOST_BIN_DIR} ${PROJECT_SOURCE_DIR}/tools/probe-calib/sim_probe_calib.bin
            ${PROJECT_SOURCE_DIR}/bench/golden/m4.json ${CMAKE_CURRENT_BINARY_DIR}/budget)
  set_tests_properties(probe-m4.budget PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
else()
  cortexm_missing_qemu_test(probe-m4.budget)
endif()

# Commands over the image's UART (qemu -serial pty) while it runs case1
# (commands_test.sh): ping, set-decimation 4 and read-config d_m are acked and
# the decimation takes effect.
if(PROBE_QEMU_ARM)
  add_test(NAME probe-m4.commands
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/commands_test.sh $<TARGET_FILE:probe-m4.elf> ${PROBE_HOST_BIN_DIR}
            ${PROJECT_SOURCE_DIR}/tools/probe-calib/sim_probe_calib.bin ${CMAKE_CURRENT_BINARY_DIR}/commands)
  set_tests_properties(probe-m4.commands PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400)
else()
  cortexm_missing_qemu_test(probe-m4.commands)
endif()

# probe-m4-mps2.elf: the same loop on the board's real peripherals (PL022
# SPI, CMSDK GPIO chip selects, resets and data-ready; mps2_main.cpp)
# instead of the simulated chips, under the same budgets. On qemu there is
# no ADIS16448 behind the PL022 and no GPIO model: the test checks that the
# image starts, brings up nothing (reported as such) and steps on
# without a fault. -icount shift=3: bring-up busy-waits through the
# ADIS16448 power-on and reset times (12 s of wall time at shift=0, 1.7 s
# at shift=3).
cortexm_add_image(probe-m4-mps2.elf
  STACK_SIZE ${PROBE_M4_STACK_SIZE}
  SOURCES mps2_main.cpp errno.cpp
  LIBRARIES firmware hal)
add_test(NAME probe-m4-mps2.memory
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/memory_budget.sh ${CORTEXM_SIZE} $<TARGET_FILE:probe-m4-mps2.elf>
          ${PROBE_M4_FLASH_BUDGET} ${PROBE_M4_RAM_BUDGET})
set_tests_properties(probe-m4-mps2.memory PROPERTIES TIMEOUT 30)
cortexm_add_qemu_test(NAME probe-m4-mps2 IMAGE probe-m4-mps2.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/mps2_expected_output.txt
  EXIT_CODE 0 TIMEOUT 120 ICOUNT 3 SERIAL_FILE
  SEMIHOST_ARGS probe-m4-mps2 --steps 20)
# The same with the simulated probe's blob in the calibration sector
# (mps2_main.cpp kCalibrationRegionAddr: a plain blob at slot 0), put there by
# qemu's loader.
cortexm_add_qemu_test(NAME probe-m4-mps2.calibration IMAGE probe-m4-mps2.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/mps2_calibrated_output.txt
  EXIT_CODE 0 TIMEOUT 120 ICOUNT 3 SERIAL_FILE
  LOAD_FILE ${PROJECT_SOURCE_DIR}/tools/probe-calib/sim_probe_calib.bin LOAD_ADDR 0x00100000
  SEMIHOST_ARGS probe-m4-mps2 --steps 20)
if(PROBE_STACK_USAGE)
  add_test(NAME probe-m4-mps2.stack-static
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/stack-usage.sh ${CMAKE_BINARY_DIR}
            --elf $<TARGET_FILE:probe-m4-mps2.elf> --limit ${PROBE_M4_STACK_SIZE})
  set_tests_properties(probe-m4-mps2.stack-static PROPERTIES TIMEOUT 120 LABELS stack)
endif()
