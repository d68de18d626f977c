#!/usr/bin/env bash
# Commands to the Cortex-M4 image over its UART (command handling): qemu
# puts UART0 on a pty, probe-surface opens it, sends ping, set-decimation 4
# and read-config d_m while the mission runs case1, and must get an ack for
# each, then decode every frame of the rest of the run with the telemetry at
# the new rate.
#
# usage: commands_test.sh IMAGE HOST_BIN_DIR CALIB_BLOB WORK_DIR [SEED]
# Exit 0 pass, 1 fail, 77 skip (host tools not built).
set -uo pipefail
image=$1 bin=$2 calib=$3 work=$4 seed=${5:-9008}
here=$(cd "$(dirname "$0")" && pwd)
for t in probe-sim probe-samples probe-surface; do
  [ -x "$bin/$t" ] || { echo "commands_test: $bin/$t not built (build the host preset first): skipped"; exit 77; }
done
mkdir -p "$work" && cd "$work" || exit 1
rm -f qemu.log tel.csv surface.log
"$bin/probe-sim" --scenario case1 --seed "$seed" --samples case1.csv --truth truth.csv > /dev/null || exit 1
"$bin/probe-samples" pack --in case1.csv --out case1.psmp > /dev/null || exit 1

timeout --kill-after=5 300 qemu-system-arm -M mps2-an386 -nographic -monitor none -serial pty \
  -semihosting-config "enable=on,target=native,arg=probe-m4,arg=--samples,arg=case1.psmp,arg=--calib,arg=$calib" \
  -icount shift=0,align=off,sleep=off -kernel "$image" > qemu.log 2>&1 &
qemu=$!
pts=""
# Up to 30 s: qemu starts slowly on a loaded 2-core machine.
for _ in $(seq 600); do
  pts=$(grep -o "/dev/pts/[0-9]*" qemu.log 2> /dev/null | head -n 1)
  [ -n "$pts" ] && break
  sleep 0.05
done
if [ -z "$pts" ]; then
  echo "commands_test: qemu did not report its pty"
  kill "$qemu" 2> /dev/null
  exit 1
fi
# --duration is only a backstop: probe-surface ends at the pty's hang-up when
# the image exits. 30 s was too short on a loaded 2-core machine (the 59 s
# mission under -icount ran longer than that, and the run lost frames).
timeout 200 "$bin/probe-surface" --in "$pts" --send ping --send "set-decimation 4" --send "read-config d_m" \
  --listen --duration 150 --csv tel.csv > surface.log 2>&1
wait "$qemu"
qrc=$?
cat surface.log
grep -a -E "^(mission|m4 )" qemu.log | tail -20
fail=0
# The image reports; mission_judge.sh judges its figures.
[ $qrc -eq 0 ] && bash "$here/mission_judge.sh" qemu.log || { echo "commands_test: the image's mission failed (exit $qrc)"; fail=1; }
for want in "ack: ping" "ack: set-decimation 4" "ack: read-config d_m" "commands: 3 frames sent, acked 3, nacked 0"; do
  grep -q "$want" surface.log || { echo "commands_test: missing '$want'"; fail=1; }
done
grep -E "^link:" surface.log | grep -q "bad 0 " || { echo "commands_test: bad frames"; fail=1; }
grep -E "^link:" surface.log | grep -q "seq gaps 0" || { echo "commands_test: sequence gaps"; fail=1; }
# Decimation 8 gives 1511 telemetry frames for the whole run; after the
# change to 4 the part still to come runs at twice the rate.
n=$(($(wc -l < tel.csv) - 1))
echo "commands_test: $n telemetry frames decoded"
[ "$n" -gt 1600 ] || { echo "commands_test: decimation 4 did not take effect ($n frames)"; fail=1; }
[ $fail -eq 0 ] && echo "commands_test: PASS" || echo "commands_test: FAIL"
exit $fail
