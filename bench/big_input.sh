#!/usr/bin/env bash
# big_input.sh: every tool that reads a file, given 1 GiB without a newline
# (DESIGN.md F6). Each must refuse it (exit non-zero) in under 5 s with
# under 64 MB of memory; the wall time and the maximum resident set size of
# each come from /usr/bin/time -v. A measurement, not a ctest test.
#
#   bench/big_input.sh [--bin DIR] [--work DIR] [--out FILE]
#
# --bin: the tools (default build/host/bin); --work: scratch folder (default
# build/bench/big_input; the 1 GiB file is made there and removed at the
# end); --out: also write the table there (bench/golden/big_input.md keeps
# the committed figures). Exit 1 when any tool takes >= 5 s, >= 64 MB, or
# exits 0; 2 when a tool or /usr/bin/time is missing.
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/build/host/bin"
work="$root/build/bench/big_input"
out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    *) echo "big_input.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
limit_s=5
limit_kb=$((64 * 1024))
if [ ! -x /usr/bin/time ]; then
  echo "big_input.sh: /usr/bin/time is missing (Debian package 'time')" >&2
  exit 2
fi
for t in probe-sim probe-eval probe-fw probe-calib probe-trace probe-surface probe-train probe-wellpath \
    probe-samples probe-plot-prep probe-plot; do
  if [ ! -x "$bin/$t" ]; then
    echo "big_input.sh: $bin/$t is missing (build the host preset first)" >&2
    exit 2
  fi
done
mkdir -p "$work"
big="$work/big.txt"
trap 'rm -f "$big"' EXIT
# 1 GiB of 'x', no newline anywhere.
head -c $((1024 * 1024 * 1024)) /dev/zero | tr '\0' x >"$big"

# Small valid files, so that the big one is the only bad input of a run.
cat >"$work/tiny.toml" <<'EOF'
[scenario]
kind = "rig"
duration_s = 2.0
EOF
"$bin/probe-sim" --scenario "$work/tiny.toml" --seed 1 --samples "$work/s.csv" --truth "$work/t.csv" \
  >"$work/setup.log" 2>&1 || { echo "big_input.sh: probe-sim could not make the small files" >&2; exit 2; }

S="$work/s.csv" T="$work/t.csv" O="$work/out"
mkdir -p "$O"
# name | command (BIG is the 1 GiB file)
cases=(
  "probe-sim --scenario|probe-sim --scenario BIG --samples $O/s.csv --truth $O/t.csv"
  "probe-eval --scenario|probe-eval --scenario BIG --seed 1"
  "probe-eval --samples|probe-eval --samples BIG --truth $T"
  "probe-eval --truth|probe-eval --samples $S --truth BIG"
  "probe-eval --settings|probe-eval --samples $S --truth $T --settings BIG"
  "probe-eval --calib|probe-eval --samples $S --truth $T --calib BIG"
  "probe-fw --samples|probe-fw --hal sim --samples BIG --out $O/o.csv"
  "probe-fw --trace|probe-fw --hal sim --trace BIG --out $O/o.csv"
  "probe-fw --calib|probe-fw --hal sim --samples $S --calib BIG --out $O/o.csv"
  "probe-fw --settings|probe-fw --hal sim --samples $S --settings BIG --out $O/o.csv"
  "probe-fw --config|probe-fw --hal linux --config BIG"
  "probe-calib --samples|probe-calib --method ellipsoid --samples BIG --out $O/c.bin"
  "probe-calib show|probe-calib show BIG"
  "probe-trace info|probe-trace info BIG"
  "probe-trace dump|probe-trace dump BIG"
  "probe-surface --in|probe-surface --in BIG --csv $O/tel.csv"
  "probe-train fit --data|probe-train fit --data BIG --inputs a --target b --name m --out-dir $O"
  "probe-train --manifest|probe-train --verify --manifest BIG"
  "probe-wellpath --in|probe-wellpath --method mcm --in BIG --out $O/w.csv"
  "probe-samples pack --in|probe-samples pack --in BIG --out $O/p.pack"
  "probe-samples info|probe-samples info BIG"
  "probe-plot-prep --samples|probe-plot-prep --samples BIG --truth $T --out $O/p.dat"
  "probe-plot-prep --truth|probe-plot-prep --samples $S --truth BIG --out $O/p.dat"
  "probe-plot-prep --params|probe-plot-prep --samples $S --truth $T --params BIG --out $O/p.dat"
  "probe-plot --samples|probe-plot --samples BIG --truth $T --out $O"
)

table="| tool and option | exit | wall s | max RSS MB | verdict | first line of stderr |
|---|---|---|---|---|---|"
status=0
for c in "${cases[@]}"; do
  name="${c%%|*}"
  cmd="${c#*|}"
  cmd="${cmd//BIG/$big}"
  # shellcheck disable=SC2086
  /usr/bin/time -v -o "$work/time.txt" timeout 60 $bin/$cmd </dev/null >"$work/stdout.txt" 2>"$work/stderr.txt"
  code=$?
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ { n = split($2, p, ":"); s = 0; for (i = 1; i <= n; ++i) s = s * 60 + p[i]; printf "%.2f", s }' "$work/time.txt")
  rss_kb=$(awk -F': ' '/Maximum resident set size/ { print $2 }' "$work/time.txt")
  rss_mb=$(awk -v k="$rss_kb" 'BEGIN { printf "%.1f", k / 1024 }')
  verdict=ok
  if [ "$code" -eq 0 ]; then verdict="ACCEPTED"; fi
  if awk -v w="$wall" -v l="$limit_s" 'BEGIN { exit !(w >= l) }'; then verdict="SLOW"; fi
  if [ "${rss_kb:-0}" -ge "$limit_kb" ]; then verdict="MEMORY"; fi
  [ "$verdict" = ok ] || status=1
  first=$(head -1 "$work/stderr.txt" | sed "s|$work|WORK|g; s/|/\\\\|/g" | cut -c1-160)
  table+=$'\n'"| \`$name\` | $code | $wall | $rss_mb | $verdict | $first |"
done
echo "$table"
if [ -n "$out" ]; then
  {
    echo "# 1 GiB without a newline, every file-reading tool (bench/big_input.sh)"
    echo
    echo "Measured $(date -u +%Y-%m-%d) on $(nproc) cores; limits: refused (exit != 0) in < ${limit_s} s with < 64 MB."
    echo "WORK is the script's scratch folder."
    echo
    echo "$table"
  } >"$out"
fi
exit $status
