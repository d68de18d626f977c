# Self-tests of hal_cortexm, run in qemu (ctest -L qemu).
# The formatter, against exact expected text.
cortexm_add_image(cortexm-format.elf SOURCES format_test.cpp)
cortexm_add_qemu_test(NAME cortexm.format IMAGE cortexm-format.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/format_test.expected)

# A crash must end the run at once with the fault's exit status (2), saying
# where it happened, instead of hanging until the timeout.
cortexm_add_image(cortexm-hardfault.elf SOURCES hardfault_test.cpp)
cortexm_add_qemu_test(NAME cortexm.hardfault IMAGE cortexm-hardfault.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/hardfault_test.expected EXIT_CODE 2 TIMEOUT 20)

# An exception without a handler: Default_Handler names it and exits 3.
cortexm_add_image(cortexm-unhandled.elf SOURCES unhandled_test.cpp)
cortexm_add_qemu_test(NAME cortexm.unhandled IMAGE cortexm-unhandled.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/unhandled_test.expected EXIT_CODE 3 TIMEOUT 20)

# The SysTick clock: across period ends, against the host clock (no -icount),
# and 2^shift ns per instruction under -icount.
cortexm_add_image(cortexm-clock.elf SOURCES clock_test.cpp)
cortexm_add_qemu_test(NAME cortexm.clock_icount IMAGE cortexm-clock.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/clock_test_icount.expected ICOUNT 10 TIMEOUT 30)
cortexm_add_qemu_test(NAME cortexm.clock_host IMAGE cortexm-clock.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/clock_test_host.expected ICOUNT OFF TIMEOUT 30)
