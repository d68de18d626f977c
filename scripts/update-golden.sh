#!/usr/bin/env bash
# Regenerate the golden figures the accuracy tests check (tests/golden/):
# run after a change that moves them on purpose, and commit the files with it.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --build build/host --target test_ahrs_chain
PROBE_UPDATE_GOLDEN=1 build/host/bin/test_ahrs_chain

cmake --build build/host --target test_eval_golden
PROBE_UPDATE_GOLDEN=1 build/host/bin/test_eval_golden

git --no-pager diff --stat -- tests/golden
