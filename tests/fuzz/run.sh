#!/usr/bin/env bash
# Build the libFuzzer targets with clang (ASan + UBSan) straight from the
# sources and run each for a bounded time. Exit 0 when no target crashed,
# 1 on a crash or a build failure, 77 (ctest SKIP) when clang++ is missing.
#
#   tests/fuzz/run.sh [--seconds N] [--work DIR] [target...]
#
# FUZZ_SECONDS (default 20) and CLANGXX (default clang++) are read from the
# environment too. Crash inputs land in DIR/artifacts/, the growing corpus in
# DIR/corpus/<target>/ (kept between runs).
set -uo pipefail

here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
seconds="${FUZZ_SECONDS:-20}"
work="${FUZZ_WORK:-$root/build/fuzz}"
cxx="${CLANGXX:-clang++}"
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    *) targets+=("$1"); shift ;;
  esac
done

if ! command -v "$cxx" >/dev/null 2>&1; then
  echo "SKIP: $cxx not found; the fuzz targets need clang with libFuzzer (scripts/setup.sh installs it)"
  exit 77
fi

# target name -> its source and the library sources it is built against.
comms_src=("$root"/comms/rs485/src/*.cpp)
modbus_src=("$root"/comms/modbus/src/*.cpp)
trace_src=("$root"/hal/trace/format.cpp "$root"/hal/trace/crc32.cpp "$root"/hal/status.cpp)
calib_src=("$root"/fusion/calibration.cpp)
csv_src=("$root"/host/io/csv.cpp "$root"/host/io/number_text.cpp "$root"/host/io/output_file.cpp)
declare -A sources=(
  [fuzz_calibration_blob]="$here/fuzz_calibration_blob.cpp ${calib_src[*]}"
  [fuzz_sample_pack]="$here/fuzz_sample_pack.cpp $root/hal/sim/sample_pack.cpp"
  [fuzz_sample_csv]="$here/fuzz_sample_csv.cpp ${csv_src[*]} -lz"
  [fuzz_frame_receiver]="$here/fuzz_frame_receiver.cpp ${comms_src[*]}"
  [fuzz_command_parser]="$here/fuzz_command_parser.cpp ${comms_src[*]}"
  [fuzz_modbus_request]="$here/fuzz_modbus_request.cpp ${modbus_src[*]}"
  [fuzz_trace_reader]="$here/fuzz_trace_reader.cpp ${trace_src[*]}"
)
includes=(-I"$root/comms/rs485/include" -I"$root/comms/modbus/include" -I"$root/hal/include"
  -I"$root/hal/trace/include" -I"$root/fusion/include" -I"$root/mathf/include" -I"$root/host/io/include"
  -I"$root/hal/sim/include")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(fuzz_frame_receiver fuzz_command_parser fuzz_modbus_request fuzz_trace_reader fuzz_calibration_blob
    fuzz_sample_csv fuzz_sample_pack)
fi

mkdir -p "$work/artifacts"
export FUZZ_WORK="$work"  # where a target may write its scratch files
status=0
for t in "${targets[@]}"; do
  if [ -z "${sources[$t]:-}" ]; then
    echo "unknown fuzz target: $t" >&2
    exit 1
  fi
  bin="$work/$t"
  echo "== $t: building"
  # shellcheck disable=SC2086
  if ! "$cxx" -std=c++20 -g -O1 -fno-omit-frame-pointer \
      -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
      "${includes[@]}" ${sources[$t]} -o "$bin"; then
    echo "FAIL: $t did not build" >&2
    status=1
    continue
  fi
  mkdir -p "$work/corpus/$t"
  echo "== $t: fuzzing for ${seconds}s"
  if "$bin" -max_total_time="$seconds" -rss_limit_mb=1024 -max_len=4096 -print_final_stats=1 \
      -artifact_prefix="$work/artifacts/$t-" "$work/corpus/$t" >"$work/$t.log" 2>&1; then
    grep -E "^stat::number_of_executed_units|^#[0-9]+ *DONE" "$work/$t.log" | tail -2
    echo "PASS: $t"
  else
    tail -40 "$work/$t.log"
    echo "FAIL: $t crashed; reproducer in $work/artifacts/ (log $work/$t.log)" >&2
    status=1
  fi
done
exit $status
