# probe-m4.elf: the Cortex-M4F image (qemu mps2-an386), and probe-m4-mps2.elf,
# the same loop on the board's real peripherals. They run the firmware and
# report; their tests (qemu runs judged there, the target's own checks,
# budgets, the host comparison) are tests/firmware/mcu's, which reads the
# sizes and budgets below.
# Stack: 12 KiB, checked by probe-m4.stack-static (the static worst chain,
# also with the exception handlers nested on it, hal/cortexm/README.md
# "Static stack analysis"). Static RAM (stack + .data + .bss) has a 32 KiB
# budget, flash (.text + .data) 128 KiB on the probe's image
# (probe-m4-mps2.elf: the loop on real peripherals). probe-m4.elf also
# carries what a probe does not: the two simulated ADIS16448s, the
# sample-pack reader and the semihosted files (it is 10 KiB larger than
# probe-m4-mps2.elf, whose PL022 and GPIO drivers it lacks), so its flash
# budget is the probe's plus 16 KiB. scripts/bench.sh measures them
# and the painted high-water mark (current figures: bench/golden/m4.json).
# Re-measure when a stage joins the loop.
set(PROBE_M4_STACK_SIZE 0x3000)
set(PROBE_M4_FLASH_BUDGET 131072)
set(PROBE_M4_SIM_FLASH_BUDGET 147456)
set(PROBE_M4_RAM_BUDGET 32768)
cortexm_add_image(probe-m4.elf
  STACK_SIZE ${PROBE_M4_STACK_SIZE}
  SOURCES main.cpp mission.cpp errno.cpp
  LIBRARIES firmware hal_sim hal adis16448_regs)

# probe-m4-mps2.elf: the loop on the board's real peripherals (PL022 SPI,
# CMSDK GPIO chip selects, resets and data-ready; mps2_main.cpp) instead of
# the simulated chips, under the same budgets.
cortexm_add_image(probe-m4-mps2.elf
  STACK_SIZE ${PROBE_M4_STACK_SIZE}
  SOURCES mps2_main.cpp errno.cpp
  LIBRARIES firmware hal)
