#!/usr/bin/env bash
# Regenerate the golden figures the accuracy tests check (tests/golden/):
# run after a change that moves them on purpose, and commit the files with it.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --build build/host --target test_ahrs_chain
PROBE_UPDATE_GOLDEN=1 build/host/bin/test_ahrs_chain

cmake --build build/host --target test_eval_golden
PROBE_UPDATE_GOLDEN=1 build/host/bin/test_eval_golden

# The held-out scenario families (tests/golden/families/).
cmake --build build/host --target test_family_golden probe-eval
PROBE_UPDATE_GOLDEN=1 build/host/bin/test_family_golden

# The Cortex-M4 image's cost (bench/golden/m4.json), when it is built.
if [[ -f build/cortex-m4/CMakeCache.txt ]] && command -v qemu-system-arm >/dev/null; then
  cmake --build build/cortex-m4 --target probe-m4.elf
  cmake --build build/host --target probe-sim probe-samples
  tests/firmware/mcu/budget_golden.sh arm-none-eabi-size build/cortex-m4/bin/probe-m4.elf build/host/bin \
    tools/probe-calib/sim_probe_calib.bin bench/golden/m4.json build/cortex-m4/budget-update --update
fi

git --no-pager diff --stat -- tests/golden bench/golden
