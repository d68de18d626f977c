#!/usr/bin/env bash
# Judges a mission of probe-m4.elf from its console log: the image reports
# its figures and judges nothing, this script says whether they are right.
# One `ok`/`FAIL` line per judgement:
#   - every unit present came up ("mission: units up U of N", U = N > 0);
#   - the loop ran to the end of the samples, with fused ticks;
#   - on the built-in source: 205 ticks in its 1 s, every one with both IMUs
#     valid; on a pack: every row read (R of R), none missed by the chips,
#     the pack read to its end without an error;
#   - no CRC or bus error on either unit, no SPI protocol violation at either
#     simulated chip;
#   - no frame dropped by the link and no failed UART write;
#   - no scheduler tick missed, no loop overrun;
#   - no "mission: failed:" line (the firmware's own failures).
# host_compare.sh, budget_golden.sh, commands_test.sh and scripts/bench.sh
# call it on their pack runs; ctest probe-m4 holds the same judgements for
# the built-in source as lines of expected_output.txt.
#
# usage: mission_judge.sh LOG
# Exit 0 every judgement holds, 1 one does not (or the log lacks a line).
set -uo pipefail
log=$1
[ -f "$log" ] || { echo "mission_judge: no log $log"; exit 1; }
fail=0
judge() {  # judge OK WHAT
  if [ "$1" -eq 1 ]; then
    echo "ok   mission: $2"
  else
    echo "FAIL mission: $2"
    fail=1
  fi
}
# The first line matching the regex $1 (extended), or nothing.
first() { grep -a -m 1 -E "$1" "$log"; }
# The number after the word $2 in the first line matching $1, or -1.
field() {
  local v
  v=$(first "$1" | awk -v k="$2" '{ gsub(/[(),]/, " "); for (i = 1; i < NF; i++) if ($i == k) { print $(i + 1); exit } }')
  [[ $v =~ ^[0-9]+$ ]] && echo "$v" || echo -1
}

up=$(field '^mission: units up [0-9]+ of [0-9]+$' up)
present=$(field '^mission: units up [0-9]+ of [0-9]+$' of)
judge $((up > 0 && up == present)) "every unit came up ($up of $present)"

end='^mission: end end of samples, ticks [0-9]+ \(boot [0-9]+\), quiet [0-9]+, disturbed [0-9]+, both IMUs valid [0-9]+$'
ticks=$(field "$end" ticks) quiet=$(field "$end" quiet) disturbed=$(field "$end" disturbed) both=$(field "$end" valid)
judge $((ticks >= 0)) "ran to the end of the samples"
judge $((ticks > 0 && quiet >= 0 && disturbed >= 0 && quiet + disturbed > 0)) \
  "fused ticks ($quiet quiet, $disturbed disturbed of $ticks)"
if first '^mission: built-in source' > /dev/null; then
  judge $((ticks == 205 && both == 205)) "205 ticks in 1 s, every one with both IMUs ($ticks, $both)"
else
  pack='^mission: pack rows read [0-9]+ of [0-9]+, misses [0-9]+, end of pack$'
  read_rows=$(field "$pack" read) rows=$(field "$pack" of) misses=$(field "$pack" misses)
  judge $((rows > 0 && read_rows == rows && misses == 0)) \
    "every pack row read and checked, none missed ($read_rows of $rows, misses $misses)"
fi

bad=0
for u in A B; do
  re="^m4 unit $u samples_ok [0-9]+ crc_errors [0-9]+ bus_errors [0-9]+ chip_violations [0-9]+$"
  crc=$(field "$re" crc_errors) bus=$(field "$re" bus_errors) viol=$(field "$re" chip_violations)
  ((crc == 0 && bus == 0)) || bad=1
  ((viol == 0)) || bad=$((bad | 2))
done
judge $(((bad & 1) == 0)) "no CRC or bus errors"
judge $(((bad & 2) == 0)) "no SPI protocol violations"

link='^m4 link telemetry [0-9]+ status [0-9]+ events [0-9]+ frames_dropped [0-9]+ bytes_sent [0-9]+ tx_write_errors [0-9]+ uart_overruns [0-9]+$'
dropped=$(field "$link" frames_dropped) write_errors=$(field "$link" tx_write_errors)
judge $((dropped == 0 && write_errors == 0)) "no frame dropped by the link ($dropped, write errors $write_errors)"

timing='^m4 loop overruns [0-9]+ missed_ticks [0-9]+ max_work_ns [0-9]+ watchdog_pets [0-9]+$'
overruns=$(field "$timing" overruns) missed=$(field "$timing" missed_ticks)
judge $((overruns == 0 && missed == 0)) "no scheduler tick missed, no loop overrun ($missed, $overruns)"

if first '^mission: failed: ' > /dev/null; then
  first '^mission: failed: '
  judge 0 "the firmware did not fail"
fi
exit $fail
