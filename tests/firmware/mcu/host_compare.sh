#!/usr/bin/env bash
# The Cortex-M4 image against the host build on the same input:
# probe-sim writes 60 s of case1, probe-samples packs it, qemu runs
# probe-m4.elf on the pack with its UART0 stream in a file, probe-fw runs the
# same samples on the host with the stream in another file, probe-surface
# decodes both. Every frame must decode on both sides, the same telemetry
# frames must come out, the sensor values must be identical, and every
# estimate must agree within the tolerance below; the largest difference of
# every column is printed.
#
# usage: host_compare.sh IMAGE HOST_BIN_DIR CALIB_BLOB WORK_DIR [SEED]
# Exit 0 pass, 1 fail, 77 skip (host tools not built: build the host preset).
set -uo pipefail
image=$1 bin=$2 calib=$3 work=$4 seed=${5:-9007}
here=$(cd "$(dirname "$0")" && pwd)

for t in probe-sim probe-samples probe-fw probe-surface; do
  if [ ! -x "$bin/$t" ]; then
    echo "host_compare: $bin/$t not built (build the host preset first): skipped"
    exit 77
  fi
done
mkdir -p "$work" && cd "$work" || exit 1
rm -f m4.bin host.bin ./*_tel.csv

"$bin/probe-sim" --scenario case1 --seed "$seed" --samples case1.csv --truth truth.csv > /dev/null || exit 1
"$bin/probe-samples" pack --in case1.csv --out case1.psmp || exit 1

# The image: -icount shift=0 (one ns = one instruction), UART0 into m4.bin.
timeout --kill-after=5 600 qemu-system-arm -M mps2-an386 -nographic -monitor none \
  -serial file:m4.bin \
  -semihosting-config "enable=on,target=native,arg=probe-m4,arg=--samples,arg=case1.psmp,arg=--calib,arg=$calib" \
  -icount shift=0,align=off,sleep=off -kernel "$image" > m4.log 2>&1
rc=$?
grep -a -E "^(mission|m4 |stack)" m4.log
# The image reports; mission_judge.sh judges its figures.
if [ $rc -ne 0 ] || ! bash "$here/mission_judge.sh" m4.log; then
  echo "host_compare: the image's mission failed (exit $rc)"
  exit 1
fi

"$bin/probe-fw" --hal sim --samples case1.csv --calib "$calib" --rs485 host.bin > host.log 2>&1 || {
  cat host.log
  exit 1
}

fail=0
for side in m4 host; do
  "$bin/probe-surface" --in "$side.bin" --csv "${side}_tel.csv" > "${side}_decode.log" 2>&1 || fail=1
  line=$(grep -E "^link:" "${side}_decode.log")
  echo "$side $line"
  # Every frame decodes and none is missing.
  if ! echo "$line" | grep -q "bad 0 " || ! echo "$line" | grep -q "seq gaps 0"; then
    echo "host_compare: $side stream has bad frames or gaps"
    fail=1
  fi
done
[ $fail -eq 0 ] || exit 1

# Column by column. Azimuths and toolfaces are compared on the circle.
# Tolerances: the sensor columns (rates) must be identical (the same chips,
# driver and calibration); the reported estimates within 0.01 deg; the SLF's
# own azimuth within 0.02 deg and its weights within 0.02. Float rounding and
# libm (newlib's sinf/atan2f are not glibc's, the M4 fuses multiply-adds) are
# amplified in the SLF: its weights are w = 1/(e^2 + e0^2)^2, so a relative
# change r of a modelled error is ~4r of weight, and the error models'
# consequents cancel large coefficients (slf_mag has +-3000 beside 10s).
# The largest differences are printed below (current figures:
# firmware/mcu/README.md). The SL-KF can amplify the builds' differences
# ~15x through its modelled Q and R (a retrain can move the reported azimuth
# by hundredths of a degree while the SLF stays within 0.003 deg): if this
# check fails after a retrain, that is where to look, not at the tolerance.
paste -d, host_tel.csv m4_tel.csv | awk -F, '
  NR == 1 { n = NF / 2; for (i = 1; i <= n; i++) name[i] = $i; next }
  {
    rows++
    for (i = 1; i <= n; i++) {
      a = $i; b = $(i + n)
      if (name[i] == "health" || name[i] == "flags" || name[i] == "seq" || name[i] == "t_us" || name[i] == "tick") {
        if (a != b) { exact[i]++ }
        continue
      }
      d = a - b; if (d < 0) d = -d
      if (name[i] ~ /azimuth|toolface/ && d > 180) d = 360 - d
      if (d > mx[i]) { mx[i] = d; at[i] = $2 / 1e6 }
    }
  }
  END {
    bad = 0
    printf "telemetry frames compared: %d\n", rows
    for (i = 1; i <= n; i++) {
      if (name[i] == "health" || name[i] == "flags" || name[i] == "seq" || name[i] == "t_us" || name[i] == "tick") {
        printf "  %-24s %s\n", name[i], (exact[i] ? exact[i] " rows differ" : "identical")
        if (exact[i]) bad = 1
        continue
      }
      tol = 0.01
      if (name[i] ~ /^rate_/) tol = 0
      if (name[i] ~ /^w_/) tol = 0.02
      if (name[i] == "slf_azimuth_deg") tol = 0.02
      printf "  %-24s max |host - m4| %.3g (at t = %.3f s)%s\n", name[i], mx[i], at[i], (mx[i] > tol ? "  > tolerance " tol : "")
      if (mx[i] > tol) bad = 1
    }
    exit bad
  }'
cmp_rc=$?
hr=$(($(wc -l < host_tel.csv) - 1))
mr=$(($(wc -l < m4_tel.csv) - 1))
if [ "$hr" -ne "$mr" ] || [ "$hr" -lt 1000 ]; then
  echo "host_compare: telemetry frames host $hr, m4 $mr"
  exit 1
fi
if [ $cmp_rc -ne 0 ]; then
  echo "host_compare: FAIL"
  exit 1
fi
echo "host_compare: PASS"
