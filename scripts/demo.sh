#!/usr/bin/env bash
# The README's first command: set up, build, simulate the thesis's case 1 on
# the simulated board (two register-level ADIS16448s), run the firmware loop on
# it, replay the recorded SPI trace, score every azimuth source and the
# baseline KFs with probe-eval, draw the thesis's figures, and print what the
# probe saw.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
# Only what the demo runs (scripts/test.sh builds everything).
cmake --preset host >/dev/null
cmake --build --preset host -j "$(nproc)" --target probe-sim probe-fw probe-trace probe-eval probe-plot probe-plot-prep
bin=build/host/bin
out=build/demo
mkdir -p "$out"

echo "== simulating case1 (seed 1001) =="
"$bin/probe-sim" --scenario case1 --seed 1001 --samples "$out/case1_samples.csv" --truth "$out/case1_truth.csv"
echo "== firmware on the simulated board =="
"$bin/probe-fw" --hal sim --samples "$out/case1_samples.csv" --calib sim --out "$out/case1_fw.csv" --record "$out/case1.trc"
echo "== replaying the recorded SPI trace =="
"$bin/probe-fw" --hal sim --trace "$out/case1.trc" --out "$out/case1_replay.csv" >"$out/case1_replay.txt"
head -1 "$out/case1_replay.txt"
# The trace holds the SPI traffic, the depth readings and the calibration
# read from storage (format version 3), so the replay (no --calib: the
# recorded one) must write an --out equal to the live run's byte for byte: sensors,
# every estimate, md_m and the DAD-KF positions.
if cmp -s "$out/case1_fw.csv" "$out/case1_replay.csv"; then
  echo "replay output identical to the live run (every column of every tick, DAD-KF positions included)"
else
  echo "replay output DIFFERS from the live run" >&2
  exit 1
fi
echo "== probe-eval: every azimuth source and the baseline KFs against the truth =="
"$bin/probe-eval" --samples "$out/case1_samples.csv" --truth "$out/case1_truth.csv" --mounting rig --calib sim --out-dir "$out/eval"
"$bin/probe-eval" --samples "$out/case1_samples.csv" --truth "$out/case1_truth.csv" --mounting rig --calib sim --json >"$out/case1_eval.json"
echo "== plots (thesis Fig 4.1.7-4.1.9, 4.1.11) =="
# probe-eval knows the disturbance intervals when it simulates the scenario itself.
"$bin/probe-eval" --scenario case1 --seed 1001 --out-dir "$out/eval" >/dev/null
"$bin/probe-plot-eval" --dir "$out/eval" --title "case1 seed 1001"
"$bin/probe-plot" --samples "$out/case1_samples.csv" --truth "$out/case1_truth.csv" --out "$out/plots"
echo "== first SPI transfers of the trace =="
# (into a file first: `| head` would end probe-trace with SIGPIPE under pipefail)
"$bin/probe-trace" dump "$out/case1.trc" >"$out/case1_trace.txt"
head -5 "$out/case1_trace.txt"
echo "outputs in $out/"
