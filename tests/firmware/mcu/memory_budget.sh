#!/usr/bin/env bash
# The image's memory budgets, counted as scripts/bench.sh counts them:
# flash = .text + .data (arm-none-eabi-size's text and data: code, read-only
# data and the initial values of .data), static RAM = .data + .bss, the bss
# including the reserved main stack (a NOLOAD section size counts in bss).
# Prints both with their room and fails when either is over its budget.
#
# usage: memory_budget.sh SIZE_TOOL IMAGE FLASH_BUDGET RAM_BUDGET
# Exit 0 pass, 1 over a budget or no size read.
set -uo pipefail
size_tool=$1 image=$2 flash_budget=$3 ram_budget=$4

read -r text data bss _ < <("$size_tool" "$image" | awk 'NR == 2')
if [[ -z "${bss:-}" ]]; then
  echo "memory_budget: no size read from $image"
  exit 1
fi
stack=$("$size_tool" -A "$image" | awk '$1 == ".stack" { print $2 }')
flash=$((text + data))
ram=$((data + bss))
echo "flash $flash of $flash_budget B ($((flash_budget - flash)) B of room): text $text + data $data"
echo "static RAM $ram of $ram_budget B ($((ram_budget - ram)) B of room): data $data + bss $bss (stack ${stack:-0} of it)"
status=0
if ((flash > flash_budget)); then
  echo "FAIL: flash over its budget by $((flash - flash_budget)) B"
  status=1
fi
if ((ram > ram_budget)); then
  echo "FAIL: static RAM over its budget by $((ram - ram_budget)) B"
  status=1
fi
exit $status
