#!/usr/bin/env bash
# Retrain the SLF / SL-KF error models (thesis §4.1.2, §4.2.1) from simulated
# rig runs, and write the tables into anfis/generated/.
#
#   scripts/train-models.sh [BUILD_DIR]      (default build/host)
#
# 1. probe-eval --set training.out_dir=DIR runs the probe's whole chain on every
#    training run below and appends each model's inputs and teaching error
#    |estimate - encoder truth| to anfis/data/*.csv (committed: --verify
#    retrains from them byte for byte).
# 2. probe-train --regenerate fits every line of anfis/models/manifest.txt.
# 3. The rate and SL-KF inputs depend on the SLF's own output, so 1-2 run a
#    second time with the first round's models compiled in.
#
# Training runs (write down what trained the models, DESIGN.md §8):
#   case1 and case2, seeds 101-103; anfis/training/train_*.toml, seeds 201-202,
#   and seed 203 of the same with probe-eval --set orientation.gyro_rest_bias=false.
# Never trained on: seeds 1001 (demo), 9001-9006 and 9101 (tests), and the
# verify1 / verify2 scenarios (the thesis's "without further training" check).
# Well-path two-level ANFIS (thesis §5.2.2-5.2.3, manifest lines wellpath_*):
#   field65 seeds 201-210 and anfis/training/wellpath_field_*.toml seeds
#   201-205, exported with probe-eval --set training.wellpath_out_dir=DIR into
#   anfis/data/wellpath_*.csv (the station angles come from the magnetometers
#   and accelerometers, not the SLF, so the same rows come out in both rounds).
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build/host}"
data=anfis/data
runs=()
for s in 101 102 103; do runs+=("case1:$s" "case2:$s"); done
for f in anfis/training/train_*.toml; do
  for s in 201 202; do runs+=("$f:$s"); done
done
# And the same motions with the in-run gyro bias off (seed 203): the probe
# finds no rest while drilling vibrates it, and then its gyros drift as the
# thesis's do; the error models must have seen that case too.
norest_runs=()
for f in anfis/training/train_*.toml; do norest_runs+=("$f:203"); done

wellpath_runs=()
for s in 201 202 203 204 205 206 207 208 209 210; do wellpath_runs+=("field65:$s"); done
for f in anfis/training/wellpath_field_*.toml; do
  for s in 201 202 203 204 205; do wellpath_runs+=("$f:$s"); done
done

build_tools() {
  # The model bindings pick the tables up with __has_include, which the
  # build's dependency scan does not track: a table that appeared, vanished
  # or changed its input count must recompile them.
  touch fusion/slf_models.cpp fusion/acc_corr_models.cpp fusion/wellpath_anfis.cpp
  cmake --build "$build" --target probe-eval probe-train
}

export_data() {
  rm -f "$data"/slf_*.csv "$data"/slkf_*.csv "$data"/acc_corr_*.csv
  mkdir -p "$data"
  for r in "${runs[@]}"; do
    "$build/bin/probe-eval" --scenario "${r%:*}" --seed "${r##*:}" --set training.out_dir="$data" \
      --set training.stride=64 > /dev/null
  done
  for r in "${norest_runs[@]}"; do
    "$build/bin/probe-eval" --scenario "${r%:*}" --seed "${r##*:}" --set training.out_dir="$data" \
      --set training.stride=64 --set orientation.gyro_rest_bias=false > /dev/null
  done
  echo "train-models: $(cat "$data"/*.csv | wc -l) rows from $((${#runs[@]} + ${#norest_runs[@]})) runs" >&2
}

export_wellpath_data() {
  rm -f "$data"/wellpath_*.csv
  mkdir -p "$data"
  for r in "${wellpath_runs[@]}"; do
    "$build/bin/probe-eval" --scenario "${r%:*}" --seed "${r##*:}" --set training.wellpath_out_dir="$data" > /dev/null
  done
  echo "train-models: $(cat "$data"/wellpath_*.csv | wc -l) well-path rows from ${#wellpath_runs[@]} runs" >&2
}

# Round 1 fits the SLF models and the acceleration-correction models
# (acc_corr_*: their inputs do not depend on the SLF): the SL-KF inputs need a trained SLF
# (untrained, its modelled errors are constant). Round 2 fits everything on
# data exported with round 1's SLF compiled in.
first_manifest="$(mktemp)"
trap 'rm -f "$first_manifest"' EXIT
grep -v -- '--name slkf_' anfis/models/manifest.txt > "$first_manifest"
for round in 1 2; do
  echo "train-models: round $round" >&2
  build_tools
  export_data
  export_wellpath_data
  if [ "$round" = 1 ]; then
    "$build/bin/probe-train" --regenerate --quiet --manifest "$first_manifest"
  else
    "$build/bin/probe-train" --regenerate --quiet
  fi
done
build_tools
"$build/bin/probe-train" --verify --quiet
echo "train-models: done; check with: $build/bin/probe-eval --scenario case1 --seed 9001" >&2
