#!/usr/bin/env bash
# Build the libFuzzer targets with clang (ASan + UBSan) straight from the
# sources and run each for a bounded time. Exit 0 when no target crashed,
# 1 on a crash or a build failure, 77 (ctest SKIP) when clang++ is missing.
#
#   tests/fuzz/run.sh [--seconds N] [--work DIR] [target...]
#
# FUZZ_SECONDS (default 20) and CLANGXX (default clang++) are read from the
# environment too. Crash inputs land in DIR/artifacts/, the growing corpus in
# DIR/corpus/<target>/ (kept between runs), the seeds (the repository's own
# valid files, behind the mode byte that makes a target read them as they
# are) in DIR/seeds/<target>/. A target named NAME_m4 is NAME built with the
# flags the Cortex-M4 build compiles the probe path with (see m4_flags). A
# binary newer than every source and header of the tree is not rebuilt.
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
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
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
csv_src=("$root"/host/io/csv.cpp "$root"/host/io/line_source.cpp "$root"/host/io/number_text.cpp
  "$root"/host/io/output_file.cpp)
text_src=("$root"/host/io/line_source.cpp "$root"/host/io/number_text.cpp -lz)
# probe-sim's scenario model without the simulator itself (which runs the firmware).
sim_src=()
for f in "$root"/tools/probe-sim/src/*.cpp; do
  case "$f" in */simulator.cpp | */trace_sink.cpp) ;; *) sim_src+=("$f") ;; esac
done
driver_src=("$root"/drivers/adis16448/adis16448.cpp "$root"/hal/sim/adis16448_sim.cpp "$root"/hal/sim/sim_bus.cpp
  "$root"/hal/sim/lines.cpp "$root"/hal/status.cpp)
declare -A sources=(
  [fuzz_calibration_blob]="$here/fuzz_calibration_blob.cpp ${calib_src[*]}"
  [fuzz_sample_pack]="$here/fuzz_sample_pack.cpp $root/hal/sim/sample_pack.cpp"
  [fuzz_sample_csv]="$here/fuzz_sample_csv.cpp ${csv_src[*]} -lz"
  [fuzz_frame_receiver]="$here/fuzz_frame_receiver.cpp ${comms_src[*]}"
  [fuzz_command_parser]="$here/fuzz_command_parser.cpp ${comms_src[*]}"
  [fuzz_modbus_request]="$here/fuzz_modbus_request.cpp ${modbus_src[*]}"
  [fuzz_trace_reader]="$here/fuzz_trace_reader.cpp ${trace_src[*]}"
  [fuzz_can_command]="$here/fuzz_can_command.cpp $root/comms/can/src/tool_bus.cpp"
  [fuzz_adis16448]="$here/fuzz_adis16448.cpp ${driver_src[*]}"
  [fuzz_number_text]="$here/fuzz_number_text.cpp ${text_src[*]}"
  [fuzz_command_text]="$here/fuzz_command_text.cpp $root/tools/probe-surface/command_text.cpp ${comms_src[*]} ${text_src[*]}"
  [fuzz_survey_csv]="$here/fuzz_survey_csv.cpp $root/tools/probe-wellpath/survey_csv.cpp ${text_src[*]}"
  [fuzz_settings_toml]="$here/fuzz_settings_toml.cpp $root/tools/common/settings_toml.cpp $root/fusion/slf_models.cpp $root/fusion/geometry.cpp ${text_src[*]}"
  [fuzz_board_config]="$here/fuzz_board_config.cpp $root/hal/linux/src/config.cpp $root/hal/linux/src/serial.cpp $root/hal/linux/src/sys.cpp $root/hal/status.cpp ${text_src[*]}"
  [fuzz_scenario_toml]="$here/fuzz_scenario_toml.cpp ${sim_src[*]} ${text_src[*]}"
)
# Seeds: "MODE_BYTE FILE..." (globs from the repository root); each file
# becomes one seed, the mode byte (decimal) first.
declare -A seed_files=(
  [fuzz_settings_toml]="0 tests/fuzz/seeds/settings.toml hal/linux/probe.example.toml"
  [fuzz_board_config]="0 hal/linux/probe.example.toml"
  [fuzz_scenario_toml]="0 tools/probe-sim/scenarios/*.toml anfis/training/*.toml tests/eval/data/*.toml"
  [fuzz_survey_csv]="0 tests/data/wells/clearance_set/*.csv"
  [fuzz_survey_csv_ft]="1 tests/data/wells/*.csv"
)
# Inputs longer than the repository's largest valid file of that kind are
# not needed; the others stay at 4096.
declare -A max_len=([fuzz_scenario_toml]=8192 [fuzz_settings_toml]=20480 [fuzz_board_config]=8192
  [fuzz_survey_csv]=8192)
# Extra flags per target. The TOML readers are fuzzed as the tools ship
# them, with NDEBUG (RelWithDebInfo): toml++'s internal assertions are then
# compiled out (one fires on "[" followed by a NUL byte; without it the
# parser reports a clean parse error).
declare -A extra_flags=([fuzz_settings_toml]=-DNDEBUG [fuzz_board_config]=-DNDEBUG [fuzz_scenario_toml]=-DNDEBUG)
includes=(-I"$root/comms/rs485/include" -I"$root/comms/modbus/include" -I"$root/comms/can/include"
  -I"$root/hal/include" -I"$root/hal/trace/include" -I"$root/hal/sim/include" -I"$root/hal/linux/include"
  -I"$root/fusion/include" -I"$root/mathf/include" -I"$root/anfis/include" -I"$root/anfis/generated"
  -I"$root/host/io/include" -I"$root/drivers/adis16448/include" -I"$root/firmware/include"
  -I"$root/tools/common/include" -I"$root/tools/probe-wellpath/include" -I"$root/tools/probe-sim/include"
  -I"$root/tools/probe-surface" -isystem /usr/include/eigen3)
# The Cortex-M4 build's C++ flags for the probe path (cmake/arm-none-eabi.cmake,
# cmake/probe.cmake's EIGEN_NO_MALLOC), as far as a host clang goes: no
# exceptions, no RTTI, no thread-safe statics, no atexit destructors, no
# errno from maths. Not reproduced: the 32-bit ABI and the single-precision
# FPU (double is software on the M4).
m4_flags=(-fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit -fno-math-errno -DEIGEN_NO_MALLOC)
m4_ok=" fuzz_sample_pack fuzz_calibration_blob fuzz_can_command fuzz_adis16448 fuzz_command_parser "
if [ ${#targets[@]} -eq 0 ]; then
  targets=(fuzz_frame_receiver fuzz_command_parser fuzz_modbus_request fuzz_trace_reader fuzz_calibration_blob
    fuzz_sample_csv fuzz_sample_pack fuzz_can_command fuzz_adis16448 fuzz_number_text fuzz_command_text
    fuzz_survey_csv fuzz_settings_toml fuzz_board_config fuzz_scenario_toml
    fuzz_sample_pack_m4 fuzz_calibration_blob_m4 fuzz_can_command_m4 fuzz_adis16448_m4 fuzz_command_parser_m4)
fi

# Writes target $1's seeds into $2 (from seed_files, and NAME_ft style extras).
make_seeds() {
  local t="$1" dir="$2" key spec mode f
  mkdir -p "$dir"
  for key in "$t" "${t}_ft"; do
    spec="${seed_files[$key]:-}"
    [ -n "$spec" ] || continue
    mode="${spec%% *}"
    for f in $(cd "$root" && eval "ls -d ${spec#* }" 2>/dev/null); do
      { printf "\\$(printf '%03o' "$mode")"; cat "$root/$f"; } >"$dir/$mode-$(echo "$f" | tr '/' '_')"
    done
  done
}

mkdir -p "$work/artifacts"
export FUZZ_WORK="$work"  # where a target may write its scratch files
status=0
for t in "${targets[@]}"; do
  base="$t"
  flags=()
  if [[ $t == *_m4 ]]; then
    base="${t%_m4}"
    if [[ $m4_ok != *" $base "* ]]; then
      echo "no M4 configuration for fuzz target: $base" >&2
      exit 1
    fi
    flags=("${m4_flags[@]}")
  fi
  [ -z "${extra_flags[$base]:-}" ] || flags+=("${extra_flags[$base]}")
  if [ -z "${sources[$base]:-}" ]; then
    echo "unknown fuzz target: $t" >&2
    exit 1
  fi
  bin="$work/$t"
  if [ -x "$bin" ] && [ -z "$(find "$root" -path "$root/build" -prune -o -newer "$bin" \( -name '*.cpp' -o -name '*.hpp' \
      -o -name '*.h' -o -name run.sh \) -print -quit)" ]; then
    echo "== $t: up to date"
  else
    echo "== $t: building${flags[*]:+ with ${flags[*]}}"
    # shellcheck disable=SC2086
    if ! "$cxx" -std=c++20 -g -O1 -fno-omit-frame-pointer \
        -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all "${flags[@]}" \
        "${includes[@]}" ${sources[$base]} -o "$bin.tmp"; then
      echo "FAIL: $t did not build" >&2
      status=1
      continue
    fi
    mv "$bin.tmp" "$bin"
  fi
  mkdir -p "$work/corpus/$t"
  seeds=()
  if [ -n "${seed_files[$base]:-}" ]; then
    make_seeds "$base" "$work/seeds/$t"
    seeds=("$work/seeds/$t")
  fi
  echo "== $t: fuzzing for ${seconds}s"
  if "$bin" -max_total_time="$seconds" -rss_limit_mb=1024 -max_len="${max_len[$base]:-4096}" -print_final_stats=1 \
      -artifact_prefix="$work/artifacts/$t-" "$work/corpus/$t" "${seeds[@]}" >"$work/$t.log" 2>&1; then
    grep -E "^stat::number_of_executed_units|^#[0-9]+ *DONE" "$work/$t.log" | tail -2
    echo "PASS: $t"
  else
    tail -40 "$work/$t.log"
    echo "FAIL: $t crashed; reproducer in $work/artifacts/ (log $work/$t.log)" >&2
    status=1
  fi
done
exit $status
