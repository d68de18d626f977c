#!/usr/bin/env bash
# The README's second command: set up, build the host and Cortex-M4 presets,
# run every test with ctest. Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh host cortex-m4
status=0
ctest --preset host -j "$(nproc)" || status=1
ctest --preset cortex-m4 || status=1
exit $status
