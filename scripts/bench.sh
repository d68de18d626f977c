#!/usr/bin/env bash
# bench.sh [HOST_BUILD_DIR] [M4_BUILD_DIR]: the probe's budget numbers.
# Builds bench_probe (host, default build/host) and, when arm-none-eabi-g++
# exists, the Cortex-M4F image (default build/cortex-m4); runs the benchmark,
# reads the image's size, its qemu stack line and its static worst stack
# chain (scripts/stack-usage.sh, from the .ci files PROBE_STACK_USAGE writes),
# and writes build/bench/bench.md and build/bench/bench.json (see
# bench/README.md).
# Needs only bash, cmake, ninja and awk. BENCH_JOBS sets the build's -j (1).
set -euo pipefail
cd "$(dirname "$0")/.."
host_dir=${1:-build/host}
m4_dir=${2:-build/cortex-m4}
jobs=${BENCH_JOBS:-1}
out=build/bench
mkdir -p "$out"
log="$out/bench.log"
: >"$log"

fail() { echo "bench.sh: $*" >&2; exit 1; }
command -v awk >/dev/null || fail "awk not found"

# --- host: configure (preset when it is the preset's dir), build, run --------
if [[ ! -f "$host_dir/CMakeCache.txt" ]]; then
  if [[ "$host_dir" == build/host ]]; then
    cmake --preset host >>"$log"
  else
    cmake -S . -B "$host_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >>"$log"
  fi
fi
cmake --build "$host_dir" --target bench_probe -j "$jobs" >>"$log" 2>&1 ||
  fail "building bench_probe in $host_dir failed (Google Benchmark installed? see $log)"
bench_exe="$host_dir/bin/bench_probe"
[[ -x "$bench_exe" ]] || fail "$bench_exe missing"
echo "bench.sh: running $bench_exe" >&2
# Host times on a shared machine move by up to 1.5x from one run to the next:
# every benchmark runs BENCH_REPS times (default 5) and the median is reported.
reps=${BENCH_REPS:-5}
"$bench_exe" --benchmark_format=json --benchmark_repetitions="$reps" --benchmark_report_aggregates_only=true \
  >"$out/bench_probe.json" 2>>"$log" || fail "bench_probe failed (see $log)"

# Google Benchmark's JSON has one "key": value per line: pick name, cpu_time
# (ns) and the replay's x_realtime counter of each benchmark's median entry.
host_lines=$(awk '
  /"name":/ { n = $0; sub(/.*"name": *"/, "", n); sub(/".*/, "", n); if (n !~ /_median$/) n = ""; sub(/_median$/, "", n) }
  n == "" { next }
  /"cpu_time":/ { v = $0; sub(/.*: */, "", v); sub(/,.*/, "", v); t[n] = v }
  /"time_unit":/ { u = $0; sub(/.*: *"/, "", u); sub(/".*/, "", u); unit[n] = u }
  /"x_realtime":/ { v = $0; sub(/.*: */, "", v); sub(/,.*/, "", v); x[n] = v }
  END {
    f["ns"] = 1; f["us"] = 1e3; f["ms"] = 1e6; f["s"] = 1e9
    for (k in t) if (!(k in x)) printf "stage %s %.1f\n", k, t[k] * f[unit[k]]
    for (k in x) printf "x %s %.1f\n", k, x[k]
  }' "$out/bench_probe.json" | sort)
# probe-eval's replay (the budgeted figure) and probe-fw --trace's (the firmware
# alone on the recorded SPI trace).
x_realtime=$(awk '$1 == "x" && $2 == "BM_ReplayCase1/real_time" { print $3 }' <<<"$host_lines")
x_trace=$(awk '$1 == "x" && $2 == "BM_ReplayTraceCase1/real_time" { print $3 }' <<<"$host_lines")
[[ -n "$x_realtime" ]] || fail "no x_realtime in $out/bench_probe.json"
[[ -n "$x_trace" ]] || x_trace=null

# --- Cortex-M4F image: size and stack high-water mark ------------------------
flash=null ram=null ram_static=null stack=null stack_of=null
stack_static=null stack_nested=null stack_chain=null
m4_note="arm-none-eabi-g++ not found: image not built"
if command -v arm-none-eabi-g++ >/dev/null; then
  if [[ ! -f "$m4_dir/CMakeCache.txt" ]]; then
    if [[ "$m4_dir" == build/cortex-m4 ]]; then
      cmake --preset cortex-m4 >>"$log"
    else
      cmake -S . -B "$m4_dir" -G Ninja --toolchain cmake/arm-none-eabi.cmake \
        -DCMAKE_BUILD_TYPE=MinSizeRel >>"$log"
    fi
  fi
  cmake --build "$m4_dir" --target probe-m4.elf -j "$jobs" >>"$log" 2>&1 ||
    fail "building probe-m4.elf failed (see $log)"
  elf=$(find "$m4_dir" -name probe-m4.elf -type f | head -n 1)
  [[ -n "$elf" ]] || fail "probe-m4.elf not found under $m4_dir"
  read -r text data bss _ < <(arm-none-eabi-size "$elf" | awk 'NR == 2')
  flash=$((text + data))
  ram=$((data + bss))
  # The linker script reserves the main stack as a NOLOAD section that size
  # counts in bss: report it apart too.
  stack_of=$(arm-none-eabi-size -A "$elf" | awk '$1 == ".stack" { print $2 }')
  stack_of=${stack_of:-0}
  ram_static=$((ram - stack_of))
  m4_note="$elf"
  # Static worst case from the compiler's .ci call graphs (PROBE_STACK_USAGE,
  # hal/cortexm/README.md "Static stack analysis").
  if su=$(scripts/stack-usage.sh "$m4_dir" --elf "$elf" --summary 2>>"$log"); then
    stack_static=$(sed -n 's/^worst_bytes=//p' <<<"$su")
    stack_nested=$(sed -n 's/^nested_bytes=//p' <<<"$su")
    stack_chain=$(sed -n 's/^worst_chain=//p' <<<"$su")
  else
    echo "bench.sh: scripts/stack-usage.sh found no stack data in $m4_dir (see $log)" >&2
  fi
  if command -v qemu-system-arm >/dev/null; then
    # The mission on case1 seed 1001 (bench_probe's input): the image counts
    # instructions per stage on its SysTick clock, one ns per instruction
    # under -icount shift=0 (firmware/mcu/README.md).
    cmake --build "$host_dir" --target probe-sim probe-samples -j "$jobs" >>"$log" 2>&1 ||
      fail "building probe-sim/probe-samples in $host_dir failed (see $log)"
    "$host_dir/bin/probe-sim" --scenario case1 --seed 1001 --samples "$out/case1.csv" \
      --truth "$out/case1_truth.csv" >>"$log" 2>&1 || fail "probe-sim failed (see $log)"
    "$host_dir/bin/probe-samples" pack --in "$out/case1.csv" --out "$out/case1.psmp" >>"$log" 2>&1 ||
      fail "probe-samples failed (see $log)"
    calib_blob=tools/probe-calib/sim_probe_calib.bin
    qemu_rc=0
    qemu_out=$(timeout 600 qemu-system-arm -M mps2-an386 -nographic -monitor none \
      -serial "file:$out/m4_stream.bin" \
      -semihosting-config "enable=on,target=native,arg=probe-m4,arg=--samples,arg=$out/case1.psmp,arg=--calib,arg=$calib_blob" \
      -icount shift=0,align=off,sleep=off -kernel "$elf" 2>&1) || qemu_rc=$?
    printf '%s\n' "$qemu_out" >"$out/m4.log"
    cat "$out/m4.log" >>"$log"
    # The image reports its figures; its tests' judge says whether the run
    # they come from went right.
    ((qemu_rc == 0)) || fail "the image's mission run failed (exit $qemu_rc, see $log)"
    tests/firmware/mcu/mission_judge.sh "$out/m4.log" >>"$log" ||
      fail "the image's mission run went wrong (tests/firmware/mcu/mission_judge.sh, see $log)"
    line=$(grep -E '^stack: [0-9]+ of [0-9]+' <<<"$qemu_out" | tail -n 1 || true)
    if [[ -n "$line" ]]; then
      stack=$(awk '{ print $2 }' <<<"$line")
    fi
    line=$(grep -E '^m4 instructions_per_tick ' <<<"$qemu_out" || true)
    if [[ -n "$line" ]]; then
      read -r _ _ _ instr_quiet _ instr_disturbed _ instr_max <<<"$line"
    fi
    m4_stages=$(grep -E '^m4 stage ' <<<"$qemu_out" || true)
    m4_ticks=$(grep -E '^mission: end ' <<<"$qemu_out" || true)
  fi
fi
instr_quiet=${instr_quiet:-null} instr_disturbed=${instr_disturbed:-null} instr_max=${instr_max:-null}
m4_stages=${m4_stages:-}

json_str() {  # a JSON string, or null for "null"
  if [[ "$1" == null ]]; then echo null; return; fi
  local s=${1//\\/\\\\}
  s=${s//\"/\\\"}
  printf '"%s"' "$s"
}
key_of() {  # BM_OrientationCore -> orientation_core
  sed -E 's/^BM_//; s/([a-z0-9])([A-Z])/\1_\2/g' <<<"$1" | tr 'A-Z' 'a-z'
}
{
  printf '{\n  "m4f": {\n'
  printf '    "instructions_per_tick": {"quiet": %s, "disturbed": %s, "max": %s, "stages": {' \
    "$instr_quiet" "$instr_disturbed" "$instr_max"
  sep=""
  while read -r _ _ name _ q _ d _ m _; do
    [[ -n "$name" ]] || continue
    printf '%s\n      "%s": {"quiet": %s, "disturbed": %s, "max": %s}' "$sep" "$name" "$q" "$d" "$m"
    sep=","
  done <<<"$m4_stages"
  printf '\n    }},\n'
  printf '    "instructions_note": "means over the fused ticks of case1 seed 1001 (disturbed: telemetry flags mag_disturbed or shock); sim_chips is the simulated ADIS16448s inside the SPI transfers, not counted in total",\n'
  printf '    "flash_bytes": %s,\n    "ram_bytes": %s,\n' "$flash" "$ram"
  printf '    "ram_excluding_stack_bytes": %s,\n    "stack_reserved_bytes": %s,\n' "$ram_static" "$stack_of"
  printf '    "stack_bytes": %s,\n' "$stack"
  printf '    "stack_static_worst_bytes": %s,\n    "stack_static_nested_bytes": %s,\n' "$stack_static" "$stack_nested"
  printf '    "stack_worst_chain": %s\n  },\n' "$(json_str "$stack_chain")"
  printf '  "host": {\n    "replay_x_realtime": %s,\n    "replay_trace_x_realtime": %s,\n    "stages_ns": {' \
    "$x_realtime" "$x_trace"
  sep=""
  while read -r kind name ns; do
    [[ "$kind" == stage ]] || continue
    printf '%s\n      "%s": %s' "$sep" "$(key_of "$name")" "$ns"
    sep=","
  done <<<"$host_lines"
  printf '\n    }\n  }\n}\n'
} >"$out/bench.json"

# --- bench.md -----------------------------------------------------------------
{
  echo "# Probe budget ($(date -u +%Y-%m-%dT%H:%MZ), scripts/bench.sh)"
  echo
  echo "| measure | value | goal |"
  echo "|---|---|---|"
  echo "| M4F instructions per tick, quiet (mean) | ${instr_quiet} | ≤ 60 000 |"
  echo "| M4F instructions per tick, disturbed (mean) | ${instr_disturbed} | ≤ 80 000 |"
  echo "| M4F instructions per tick, worst tick | ${instr_max} | |"
  echo "| M4F flash (text+data) | ${flash} B | ≤ 147 456 B (the probe's 131 072 B + 16 KiB of simulated board) |"
  echo "| M4F static RAM (data+bss, incl. the reserved stack) | ${ram} B | ≤ 32 768 B |"
  echo "| M4F static RAM without the stack reservation | ${ram_static} B | |"
  echo "| M4F stack high-water (painted) | ${stack} of ${stack_of} B | |"
  echo "| M4F stack, static worst chain from Reset_Handler (.ci; + nested exceptions) | ${stack_static} B (${stack_nested} B) | ≤ ${stack_of} B |"
  echo "| host replay, case1 seed 1001 | ${x_realtime}× real time | ≥ 2000× |"
  echo "| host replay of the recorded SPI trace (probe-fw --trace: the firmware alone), case1 seed 1001 | ${x_trace}× real time | |"
  echo
  echo "| host stage (one call, cpu time) | ns |"
  echo "|---|---|"
  while read -r kind name ns; do
    [[ "$kind" == stage ]] && echo "| ${name#BM_} | $ns |"
  done <<<"$host_lines"
  echo
  echo "| M4F stage (instructions per tick) | quiet | disturbed | max |"
  echo "|---|---|---|---|"
  while read -r _ _ name _ q _ d _ m _; do
    [[ -n "$name" ]] && echo "| $name | $q | $d | $m |"
  done <<<"$m4_stages"
  echo
  echo "M4F image: ${m4_note}, run on case1 seed 1001 (${m4_ticks#mission: end }) under"
  echo "qemu -icount shift=0, where one ns of its SysTick clock is one instruction."
  echo "sim_chips (the register-level simulated ADIS16448s compiled into the image) is"
  echo "not part of total: a board has real chips. The stack figure is the painted"
  echo "high-water mark of that run. Host times: $bench_exe on this machine, cpu time per call, the median of $reps runs."
  if [[ "$stack_chain" != null ]]; then
    echo
    echo "Static worst stack chain (scripts/stack-usage.sh; frames in bytes, ? = no stack"
    echo "data, counted 0): $stack_chain"
  fi
} >"$out/bench.md"
cat "$out/bench.md"
