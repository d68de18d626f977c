#!/usr/bin/env bash
# The README's first command: set up, build, simulate the thesis's case 1 on
# the simulated board (two register-level ADIS16448s), run the firmware loop on
# it, replay the recorded SPI trace, draw the thesis's sensor figures, and
# print what the probe saw.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh host
bin=build/host/bin
out=build/demo
mkdir -p "$out"

echo "== simulating case1 (seed 1001) =="
"$bin/probe-sim" --scenario case1 --seed 1001 --samples "$out/case1_samples.csv" --truth "$out/case1_truth.csv"
echo "== firmware on the simulated board =="
"$bin/probe-fw" --hal sim --samples "$out/case1_samples.csv" --out "$out/case1_fw.csv" --record "$out/case1.trc"
echo "== replaying the recorded SPI trace =="
"$bin/probe-fw" --hal sim --trace "$out/case1.trc" --out "$out/case1_replay.csv" | head -1
# md_m reaches the probe from the surface, not over SPI, so a trace does not
# hold it: compare the 21 sensor columns.
if cmp -s <(cut -d, -f1-21 "$out/case1_fw.csv") <(cut -d, -f1-21 "$out/case1_replay.csv"); then
  echo "replay output identical to the live run (all sensor columns, every tick)"
else
  echo "replay output DIFFERS from the live run" >&2
  exit 1
fi
echo "== plots (thesis Fig 4.1.7-4.1.9) =="
"$bin/probe-plot" --samples "$out/case1_samples.csv" --truth "$out/case1_truth.csv" --out "$out/plots"
echo "== first SPI transfers of the trace =="
"$bin/probe-trace" dump "$out/case1.trc" | head -5
echo "outputs in $out/"
