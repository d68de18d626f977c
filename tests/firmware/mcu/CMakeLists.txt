# The Cortex-M4 images' tests (firmware/mcu builds the images): the target's
# own checks (probe-m4-target.elf, built here), the images' qemu runs against
# expected output, memory and stack budgets, the image against the host
# build, commands over its UART, its cost against bench/golden/m4.json. The
# images report figures and judge nothing: the expected outputs and
# mission_judge.sh judge them.
# A cross-build suite: the top-level CMakeLists.txt adds it there, beside
# tests/hal/cortexm. The stack size and budgets are the images' own
# (firmware/mcu/CMakeLists.txt).
foreach(v PROBE_M4_STACK_SIZE PROBE_M4_FLASH_BUDGET PROBE_M4_SIM_FLASH_BUDGET PROBE_M4_RAM_BUDGET)
  get_directory_property(${v} DIRECTORY ${PROJECT_SOURCE_DIR}/firmware/mcu DEFINITION ${v})
endforeach()
set(calib_blob ${PROJECT_SOURCE_DIR}/tools/probe-calib/sim_probe_calib.bin)

# What the probe path takes from the target, on probe-m4.elf's startup,
# linker script and stack size: .data, .bss, static constructors, the FPU,
# the ADIS16448 burst CRC on ADI's example frame, the formatter's display of
# that frame, the SysTick clock (target_checks.cpp).
cortexm_add_image(probe-m4-target.elf
  STACK_SIZE ${PROBE_M4_STACK_SIZE}
  SOURCES target_checks.cpp
  LIBRARIES hal adis16448_regs)
cortexm_add_qemu_test(NAME probe-m4.target IMAGE probe-m4-target.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/target_expected_output.txt
  EXIT_CODE 0 TIMEOUT 30 ICOUNT 0)

add_test(NAME probe-m4.memory
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/memory_budget.sh ${CORTEXM_SIZE} $<TARGET_FILE:probe-m4.elf>
          ${PROBE_M4_SIM_FLASH_BUDGET} ${PROBE_M4_RAM_BUDGET})
set_tests_properties(probe-m4.memory PROPERTIES TIMEOUT 30)
# The mission on the built-in source (1 s, both IMUs): its figures against
# expected_output.txt, which holds the judgements (every unit up, 205 ticks
# with both IMUs valid, no read error or protocol violation, no frame
# dropped, no tick missed).
cortexm_add_qemu_test(NAME probe-m4 IMAGE probe-m4.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/expected_output.txt
  EXIT_CODE 0 TIMEOUT 60 ICOUNT 0 SERIAL_FILE)

# The static worst case (scripts/stack-usage.sh, from the .ci call graphs the
# compiler writes with PROBE_STACK_USAGE): the chain from Reset_Handler, and
# that chain with the exception handlers nested on it (also counting the
# library functions' prologues), must fit the reserved stack.
if(PROBE_STACK_USAGE)
  foreach(image probe-m4 probe-m4-mps2)
    add_test(NAME ${image}.stack-static
      COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/stack-usage.sh ${CMAKE_BINARY_DIR}
              --elf $<TARGET_FILE:${image}.elf> --limit ${PROBE_M4_STACK_SIZE})
    set_tests_properties(${image}.stack-static PROPERTIES TIMEOUT 120 LABELS stack)
  endforeach()
endif()

# The judge of the pack runs below (mission_judge.sh) on a pack mission's
# log, and on it with each judged figure made wrong (mission_judge_test.sh):
# every judgement must fail when its figure is wrong.
add_test(NAME probe-m4.judge
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mission_judge_test.sh ${CMAKE_CURRENT_BINARY_DIR}/judge)
set_tests_properties(probe-m4.judge PROPERTIES TIMEOUT 60)

# The image against the host build on 60 s of case1 (host_compare.sh), its
# cost against bench/golden/m4.json and the budgets (budget_golden.sh;
# scripts/update-golden.sh rewrites the file), and commands over its UART
# (qemu -serial pty) while it runs case1 (commands_test.sh: ping,
# set-decimation 4 and read-config d_m are acked and the decimation takes
# effect). They need the host preset's tools (scripts/test.sh builds it
# first); skipped (exit 77) without.
set(PROBE_HOST_BIN_DIR "${PROJECT_SOURCE_DIR}/build/host/bin" CACHE PATH
    "host tools (probe-sim, probe-samples, probe-fw, probe-surface) for probe-m4.host-compare")
find_program(PROBE_QEMU_ARM qemu-system-arm)
if(PROBE_QEMU_ARM)
  add_test(NAME probe-m4.host-compare
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/host_compare.sh $<TARGET_FILE:probe-m4.elf> ${PROBE_HOST_BIN_DIR}
            ${calib_blob} ${CMAKE_CURRENT_BINARY_DIR}/host_compare)
  add_test(NAME probe-m4.budget
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/budget_golden.sh ${CORTEXM_SIZE} $<TARGET_FILE:probe-m4.elf>
            ${PROBE_HOST_BIN_DIR} ${calib_blob}
            ${PROJECT_SOURCE_DIR}/bench/golden/m4.json ${CMAKE_CURRENT_BINARY_DIR}/budget)
  add_test(NAME probe-m4.commands
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/commands_test.sh $<TARGET_FILE:probe-m4.elf> ${PROBE_HOST_BIN_DIR}
            ${calib_blob} ${CMAKE_CURRENT_BINARY_DIR}/commands)
  set_tests_properties(probe-m4.host-compare PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
  set_tests_properties(probe-m4.budget PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
  set_tests_properties(probe-m4.commands PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400)
else()
  foreach(name probe-m4.host-compare probe-m4.budget probe-m4.commands)
    cortexm_missing_qemu_test(${name})
  endforeach()
endif()

# probe-m4-mps2.elf on qemu: no ADIS16448 behind the PL022 and no GPIO model,
# so the test checks that the image starts, brings up nothing (reported as
# such) and steps on without a fault. -icount shift=3: bring-up busy-waits
# through the ADIS16448 power-on and reset times (12 s of wall time at
# shift=0, 1.7 s at shift=3).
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
  LOAD_FILE ${calib_blob} LOAD_ADDR 0x00100000
  SEMIHOST_ARGS probe-m4-mps2 --steps 20)
