#!/usr/bin/env bash
# mission_judge.sh on a pack mission's log (mission_judge_pack.log, the
# console of probe-m4.elf on case1) and on that log with one figure made
# wrong at a time: the log as it is must pass, and every altered log must
# fail with the judgement it breaks named on a FAIL line. So each judgement
# the images left to their tests can fail, and a printed line whose format
# drifts from the judge's fails the pack runs instead of passing them.
#
# usage: mission_judge_test.sh [WORK_DIR]
# Exit 0 pass, 1 fail.
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
judge=$here/mission_judge.sh
log=$here/mission_judge_pack.log
work=${1:-${TMPDIR:-/tmp}}
mkdir -p "$work" || exit 1
bad=$work/mission_judge_bad.log
fail=0

if out=$(bash "$judge" "$log"); then
  echo "ok   the pack log passes"
else
  printf '%s\n' "$out"
  echo "FAIL the pack log does not pass"
  fail=1
fi

# SED_SCRIPT|the judgement its FAIL line names
cases=(
  's/^mission: units up 2 of 2$/mission: units up 1 of 2/|every unit came up'
  's/^mission: end end of samples,/mission: end error,/|ran to the end of the samples'
  's/, quiet [0-9]+, disturbed [0-9]+,/, quiet 0, disturbed 0,/|fused ticks'
  's/^(mission: pack rows read [0-9]+ of )[0-9]+/\199999/|every pack row read'
  's/, misses 0,/, misses 3,/|every pack row read'
  's/, misses 0, end of pack$/, misses 0, row CRC-32 mismatch/|every pack row read'
  's/^(m4 unit B .*crc_errors )0/\12/|no CRC or bus errors'
  's/^(m4 unit A .*bus_errors )0/\11/|no CRC or bus errors'
  's/^(m4 unit A .*chip_violations )0/\14/|no SPI protocol violations'
  's/frames_dropped 0/frames_dropped 5/|no frame dropped by the link'
  's/tx_write_errors 0/tx_write_errors 1/|no frame dropped by the link'
  's/missed_ticks 0/missed_ticks 2/|no scheduler tick missed'
  's/^m4 loop overruns 0/m4 loop overruns 1/|no scheduler tick missed'
  '/^m4 link /d|no frame dropped by the link'
  '$a mission: failed: a unit did not come up|the firmware did not fail'
)
for c in "${cases[@]}"; do
  script=${c%%|*} what=${c#*|}
  sed -E "$script" "$log" > "$bad"
  if cmp -s "$log" "$bad"; then
    echo "FAIL '$script' changes nothing in the log (its line moved?)"
    fail=1
    continue
  fi
  out=$(bash "$judge" "$bad")
  rc=$?
  if [ $rc -ne 0 ] && grep -q "^FAIL mission: $what" <<< "$out"; then
    echo "ok   '$script' fails: $what"
  else
    printf '%s\n' "$out"
    echo "FAIL '$script' (exit $rc) should fail '$what'"
    fail=1
  fi
done
[ $fail -eq 0 ] && echo "mission_judge_test: PASS" || echo "mission_judge_test: FAIL"
exit $fail
