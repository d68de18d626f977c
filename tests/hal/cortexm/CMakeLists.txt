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

# CmsdkUart: every byte value and a text line out of UART0 into a file,
# compared byte for byte; read() timeouts; write() on a stuck transmitter.
cortexm_add_image(cortexm-uart.elf SOURCES uart_test.cpp)
cortexm_add_qemu_test(NAME cortexm.uart IMAGE cortexm-uart.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/uart_test.expected
  SERIAL_EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/uart_test.serial.hex TIMEOUT 30)

# TickScheduler: 2048 ticks at 204.8 Hz = 10 s exactly against CMSDK timer 0,
# fractional reload, missed ticks reported. The 10 s are polled (Idle::kSpin,
# see README.md "WFI and icount"): about 30 s of wall time at shift=0.
cortexm_add_image(cortexm-tick.elf SOURCES tick_test.cpp)
cortexm_add_qemu_test(NAME cortexm.tick IMAGE cortexm-tick.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/tick_test.expected TIMEOUT 180)

# Watchdog: petted for 1 s it stays quiet; then a hung loop ends through the
# NMI with exit status 7 (kExitWatchdog).
cortexm_add_image(cortexm-watchdog.elf SOURCES watchdog_test.cpp)
cortexm_add_qemu_test(NAME cortexm.watchdog IMAGE cortexm-watchdog.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/watchdog_test.expected EXIT_CODE 7 TIMEOUT 60)

# Semihosting file input: the command line names a data file, read through
# FileReader; a missing file fails cleanly.
cortexm_add_image(cortexm-semihost-file.elf SOURCES semihost_file_test.cpp)
cortexm_add_qemu_test(NAME cortexm.semihost_file IMAGE cortexm-semihost-file.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/semihost_file_test.expected TIMEOUT 30
  SEMIHOST_ARGS semihost_file_test ${CMAKE_CURRENT_SOURCE_DIR}/semihost_input.csv)

# Pl022Bus in loopback on qemu's PL022: ADIS16448-sized frames and bursts,
# chip-select timing (one select a burst, the stall between frames) and
# bounded failures (port disabled, BSY stuck, RX never filling).
cortexm_add_image(cortexm-pl022.elf SOURCES pl022_test.cpp)
cortexm_add_qemu_test(NAME cortexm.pl022 IMAGE cortexm-pl022.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/pl022_test.expected TIMEOUT 30)

# CMSDK GPIO lines on a RAM-backed register block driven by a port model
# (qemu 7.2 does not model the mps2 GPIO), and the timeout on qemu's GPIO0.
cortexm_add_image(cortexm-gpio.elf SOURCES gpio_test.cpp)
cortexm_add_qemu_test(NAME cortexm.gpio IMAGE cortexm-gpio.elf
  EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/gpio_test.expected TIMEOUT 30)
