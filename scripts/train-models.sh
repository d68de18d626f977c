#!/usr/bin/env bash
# Retrain the probe's ANFIS models (the SLF / SL-KF error models, thesis
# §4.1.2, §4.2.1; the acceleration correction, §3.3.2; the well-path models,
# §5.2.2-5.2.3) from simulated runs through today's chain, and write the data
# into anfis/data/ and the tables into anfis/generated/.
#
#   scripts/train-models.sh [BUILD_DIR]                        (default build/host)
#   scripts/train-models.sh --export DIR [--runs N] [BUILD_DIR]
#
# --export only exports: every training run below (or the first N of each
# list) through the chain as BUILD_DIR's probe-eval has it compiled, into
# DIR/*.csv, in the order anfis/data/ holds them. ctest
# anfis_training_data_fresh compares that with the committed rows.
#
# A model's training data depend on the models that run before it in the
# chain, so the retraining goes in stages, each exported with every earlier
# stage's final tables compiled in; a stage's data are then exactly what the
# chain with the committed tables exports:
#   1. acc_corr_*: the accelerometer differences and the gravity direction,
#      which the corrected accelerations steer: this stage repeats, each
#      round on the previous round's tables, until a round exports the data
#      the tables were fitted on, to the check's tolerance (at most
#      kAccCorrMaxRounds); a few cells of err2_g keep moving, round after
#      round, so the check lets 1 % of that column's cells off;
#   2. slf_mag, slf_gyro, slf_acc_azimuth, slf_incl_*, wellpath_*: the
#      orientation sources (gravity, the carried field and the
#      dual-accelerometer azimuths take the acceleration correction);
#   3. slf_rate_*: the rate of the SLF's fused angles;
#   4. slkf_*: the SLF's fused rates and errors, and the SL-KF's own
#      innovation, which its own variances steer; this stage runs twice
#      (kSlkfRounds), but the innovation does not settle (a table fitted
#      on it moves it again), so the committed innovation column is the
#      one the previous round's tables gave (test_training_data.cpp).
#
# Training runs (write down what trained the models, DESIGN.md §8):
#   case1 and case2, seeds 101-103; anfis/training/train_*.toml, seeds 201-202,
#   and seed 203 of the same with probe-eval --set orientation.gyro_rest_bias=false;
#   the training family rig_random (probe-sim --list-families), seeds 301-310,
#   for the SLF and SL-KF models (not the acceleration correction).
# Never trained on: the held-out families (rig_passing, tool_thermal,
# tool_wireline) and every family's seeds from 1 000 000; seeds 1001 (demo),
# 9001-9006 and 9101 (tests); and the verify1 / verify2 scenarios (the
# thesis's "without further training" check).
# Well-path two-level ANFIS (manifest lines wellpath_*):
#   field65 seeds 201-210 and anfis/training/wellpath_field_*.toml seeds
#   201-205, exported with probe-eval --set training.wellpath_out_dir=DIR into
#   anfis/data/wellpath_*.csv.
set -euo pipefail
cd "$(dirname "$0")/.."

export_dir=""
max_runs=0
while (($#)); do
  case "$1" in
    --export) export_dir="${2:?--export needs a folder}"; shift 2 ;;
    --runs) max_runs="${2:?--runs needs a count}"; shift 2 ;;
    -*) echo "train-models: unknown option $1" >&2; exit 2 ;;
    *) break ;;
  esac
done
build="${1:-build/host}"
data=anfis/data
kAccCorrMaxRounds=10
kSlkfRounds=2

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
# Drawn rig runs (random raises and turns, magnets held at the arm, hits):
# motions, magnets and timings the thesis scenarios do not have.
family_runs=()
for s in 301 302 303 304 305 306 307 308 309 310; do family_runs+=("rig_random:$s"); done

wellpath_runs=()
for s in 201 202 203 204 205 206 207 208 209 210; do wellpath_runs+=("field65:$s"); done
for f in anfis/training/wellpath_field_*.toml; do
  for s in 201 202 203 204 205; do wellpath_runs+=("$f:$s"); done
done

if ((max_runs > 0)); then
  runs=("${runs[@]:0:max_runs}")
  norest_runs=()
  family_runs=()
  wellpath_runs=("${wellpath_runs[@]:0:max_runs}")
fi

# export_all DIR: every run's rows, appended in the order of the lists.
export_all() {
  local dir="$1" r
  mkdir -p "$dir"
  rm -f "$dir"/slf_*.csv "$dir"/slkf_*.csv "$dir"/acc_corr_*.csv "$dir"/wellpath_*.csv
  for r in "${runs[@]}"; do
    "$build/bin/probe-eval" --scenario "${r%:*}" --seed "${r##*:}" --set training.out_dir="$dir" \
      --set training.stride=64 > /dev/null
  done
  for r in "${norest_runs[@]}"; do
    "$build/bin/probe-eval" --scenario "${r%:*}" --seed "${r##*:}" --set training.out_dir="$dir" \
      --set training.stride=64 --set orientation.gyro_rest_bias=false > /dev/null
  done
  # The drawn runs teach the SLF and SL-KF models only: the acceleration
  # correction's data feed back into themselves through its own tables, and
  # with these runs in they do not settle within kAccCorrMaxRounds.
  local f name
  for r in "${family_runs[@]}"; do
    rm -rf "$dir/family"
    "$build/bin/probe-eval" --family "${r%:*}" --seed "${r##*:}" --set training.out_dir="$dir/family" \
      --set training.stride=64 > /dev/null
    for f in "$dir"/family/slf_*.csv "$dir"/family/slkf_*.csv; do
      name="$(basename "$f")"
      if [[ -f "$dir/$name" ]]; then tail -n +2 "$f" >> "$dir/$name"; else cp "$f" "$dir/$name"; fi
    done
  done
  rm -rf "$dir/family"
  for r in "${wellpath_runs[@]}"; do
    "$build/bin/probe-eval" --scenario "${r%:*}" --seed "${r##*:}" --set training.wellpath_out_dir="$dir" > /dev/null
  done
}

if [[ -n "$export_dir" ]]; then
  export_all "$export_dir"
  exit 0
fi

build_tools() {
  # The model bindings pick the tables up with __has_include, which the
  # build's dependency scan does not track: a table that appeared, vanished
  # or changed its input count must recompile them.
  touch fusion/slf_models.cpp fusion/acc_corr_models.cpp fusion/wellpath_anfis.cpp
  cmake --build "$build" --target probe-eval probe-train > /dev/null
}

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# matches FRESH COMMITTED: the rule of ctest anfis_training_data_fresh
# (tests/anfis/test_training_data.cpp): same header and rows, every cell
# within one unit of the 4th significant digit (|a - b| <= 1e-3 max(|a|, |b|)),
# but for the self-fed columns: err2_g at most 1 % of its cells beyond it,
# innovation_deg not compared.
matches() {
  awk -F, 'NR == FNR { row[FNR] = $0; n = FNR; next }
    FNR == 1 { if ($0 != row[1]) exit 1
      for (i = 1; i <= NF; ++i) { lenient[i] = $i == "err2_g"; skip[i] = $i == "innovation_deg" }
      next }
    { if (!(FNR in row)) exit 1
      m = split(row[FNR], k, ","); if (m != NF) exit 1
      for (i = 1; i <= NF; ++i) {
        if (skip[i]) continue
        a = $i + 0; b = k[i] + 0; d = a - b; if (d < 0) d = -d
        if (a < 0) a = -a; if (b < 0) b = -b; if (b > a) a = b
        if (lenient[i]) ++lenient_cells
        if (d <= 1e-3 * a) continue
        if (!lenient[i]) exit 1
        ++lenient_bad
      } }
    END { if (FNR != n || lenient_bad > lenient_cells / 100) exit 1 }' "$2" "$1"
}

# stage NAME_REGEX: export through the chain as built; unless every file of
# the manifest lines whose --name matches still matches its committed one
# (unchanged=1: the tables already follow from these data), keep the
# exported data of those lines and fit them.
unchanged=0
stage() {
  local pattern="$1" name same=1
  build_tools
  export_all "$work/export"
  grep -E -- "--name ($pattern)\$" anfis/models/manifest.txt > "$work/manifest.txt"
  for name in $(sed -E 's/.*--name //' "$work/manifest.txt"); do
    [[ -f "$data/$name.csv" ]] && matches "$work/export/$name.csv" "$data/$name.csv" || same=0
  done
  echo "train-models: $(sed -E 's/.*--name //' "$work/manifest.txt" | tr '\n' ' ')$( ((same)) && echo '(unchanged)')" >&2
  unchanged=$same
  if ((!same)); then
    for name in $(sed -E 's/.*--name //' "$work/manifest.txt"); do cp "$work/export/$name.csv" "$data/$name.csv"; done
    "$build/bin/probe-train" --regenerate --quiet --manifest "$work/manifest.txt"
  fi
}

mkdir -p "$data"
for ((i = 0; i < kAccCorrMaxRounds; ++i)); do
  stage 'acc_corr_[xyz]'
  ((unchanged)) && break
done
if ((!unchanged)); then
  echo "train-models: the acc_corr data still move after $kAccCorrMaxRounds rounds" >&2
  exit 1
fi
stage 'slf_mag|slf_gyro|slf_acc_azimuth|slf_incl_acc|slf_incl_gyro|wellpath_[a-z_]+'
stage 'slf_rate_[a-z_]+'
for ((i = 0; i < kSlkfRounds; ++i)); do stage 'slkf_[a-z_]+'; done
build_tools
"$build/bin/probe-train" --verify --quiet
echo "train-models: done; check with: ctest --test-dir $build -R anfis_training_data_fresh" >&2
