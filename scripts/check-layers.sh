#!/usr/bin/env bash
# check-layers.sh: dependencies point one way (DESIGN.md §2). Lists every
# #include of a probe-path source (scripts/probe-path.sh --backends) that
# reaches a floor it may not, and exits 1 if there is any; 0 when there is
# none, 77 (ctest: skipped) outside a git work tree. ctest runs it as
# house.layers.
#
# The floors, and what each may include (besides the standard library, Eigen
# and its own floor):
#   hal            hal/include, hal/status.cpp: the interfaces. Nothing else.
#   drivers        drivers/: hal.
#   anfis          anfis/ (inference): nothing else.
#   fusion         fusion/: anfis. No hal/ or driver header: fusion takes
#                  samples in SI units and returns estimates.
#   comms          comms/: hal.
#   firmware       firmware/ (the loop, the links): drivers, fusion, anfis,
#                  comms, hal. No backend: nothing below the image's entry
#                  point knows which backend runs it.
#   firmware/mcu   the Cortex-M4 image's entry point: all of the above and
#                  the backends it runs on, hal/cortexm and hal/sim (under
#                  qemu the board's chips are the simulated ADIS16448s).
# Backends implement the hal interfaces beside the stack; nothing on it
# includes them except an entry point (firmware/mcu, and firmware/host, which
# is host-only and not checked):
#   hal/cortexm    hal.
#   hal/sim        hal, and two leaf headers of the probe path, never the
#                  reverse: adis16448/registers.hpp (the simulated chip
#                  answers in the datasheet's registers) and fusion/trig.hpp
#                  (header-only float sin/cos, CMake target fusion_trig, so
#                  the M4 image's built-in source links no newlib sinf/cosf).
#                  The simulation is the world the probe reads, not a floor
#                  below fusion: fusion never includes hal/ at all.
#   hal/linux      hal.       hal/trace   hal.
# Host-only code is never included from any of these: tools/ (prefixes
# probe/, probe_sim/, probe_eval/, ...), firmware/host (fw_host/), tests/,
# anfis/training, anfis/bench, bench/; nor host-only libraries (CLI11,
# toml++, GoogleTest, Google Benchmark, nlohmann/json, libgpiod, libmodbus,
# zlib) except by hal/linux and hal/sim, which are host-side (their files
# that the M4 image compiles are built by the cross build anyway).
#
# An include is placed by its path prefix ("fusion/...", "hal/sim/...",
# "cortexm/...", "adis16448/...", "fw_host/...", "probe/..."); a name
# without a known prefix is looked up beside the including file, then as the
# end of a path git knows; one found nowhere is reported (unresolved).
set -uo pipefail
cd "$(dirname "$0")/.." || exit 2
if ! git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  echo "check-layers: not a git work tree, skipped"
  exit 77
fi
mapfile -t files < <(scripts/probe-path.sh --backends)
if ((${#files[@]} == 0)); then
  echo "check-layers: no probe-path sources found"
  exit 2
fi
all_files=$(git ls-files --cached --others --exclude-standard)

# The floor a repository path belongs to.
floor_of_path() {
  case $1 in
    tests/*) echo tests ;;
    tools/*) echo tools ;;
    bench/*) echo bench ;;
    firmware/host/*) echo firmware/host ;;
    firmware/mcu/*) echo firmware/mcu ;;
    firmware/*) echo firmware ;;
    hal/sim/*) echo hal/sim ;;
    hal/linux/*) echo hal/linux ;;
    hal/trace/*) echo hal/trace ;;
    hal/cortexm/*) echo hal/cortexm ;;
    hal/*) echo hal ;;
    drivers/*) echo drivers ;;
    fusion/*) echo fusion ;;
    anfis/training/*) echo anfis/training ;;
    anfis/bench/*) echo anfis/bench ;;
    anfis/*) echo anfis ;;
    comms/*) echo comms ;;
    *) echo other ;;
  esac
}

# The floor an include names, from its prefix; empty when the prefix says nothing.
floor_of_prefix() {
  case $1 in
    hal/sim/*) echo hal/sim ;;
    hal/linux/*) echo hal/linux ;;
    hal/trace/*) echo hal/trace ;;
    hal/*) echo hal ;;
    cortexm/*) echo hal/cortexm ;;
    adis16448/*) echo drivers ;;
    fusion/*) echo fusion ;;
    anfis/*) echo anfis ;;
    comms/*) echo comms ;;
    firmware/*) echo firmware ;;
    fw_host/*) echo firmware/host ;;
    probe/* | probe_*/*) echo tools ;;
    test_common/*) echo tests ;;
    *) echo "" ;;
  esac
}

# May floor $1 include floor $2 (file $3)?
allowed() {
  local from=$1 to=$2 inc=$3
  [[ $from == "$to" ]] && return 0
  case $from in
    hal) return 1 ;;
    drivers | comms) [[ $to == hal ]] ;;
    anfis) return 1 ;;
    fusion) [[ $to == anfis ]] ;;
    firmware) [[ $to =~ ^(drivers|fusion|anfis|comms|hal)$ ]] ;;
    firmware/mcu) [[ $to =~ ^(firmware|drivers|fusion|anfis|comms|hal|hal/cortexm|hal/sim)$ ]] ;;
    hal/cortexm | hal/linux | hal/trace) [[ $to == hal ]] ;;
    hal/sim) [[ $to == hal || $inc == adis16448/registers.hpp || $inc == fusion/trig.hpp ]] ;;
    *) return 1 ;;
  esac
}

host_libs='^(CLI/|toml\+\+/|toml\.hpp|gtest/|gmock/|benchmark/|nlohmann/|gpiod\.h|gpiod\.hpp|modbus\.h|modbus/|zlib\.h|fl/)'

hits=()
for f in "${files[@]}"; do
  from=$(floor_of_path "$f")
  dir=$(dirname "$f")
  while IFS=$'\t' read -r ln kind inc; do
    [[ -z $inc ]] && continue
    if [[ $kind == '<' ]]; then
      if [[ $inc =~ $host_libs && $from != hal/linux && $from != hal/sim ]]; then
        hits+=("$f:$ln: #include <$inc>: a host-only library on the probe path ($from)")
      fi
      continue
    fi
    to=$(floor_of_prefix "$inc")
    if [[ -z $to ]]; then
      if [[ -f $dir/$inc ]]; then
        to=$(floor_of_path "$dir/$inc")
      else
        found=$(printf '%s\n' "$all_files" | grep -F -- "/$inc" | awk -v s="/$inc" 'substr($0, length($0) - length(s) + 1) == s' | head -1)
        if [[ -z $found ]]; then
          hits+=("$f:$ln: #include \"$inc\": unresolved (not beside the file, not a path git knows)")
          continue
        fi
        to=$(floor_of_path "$found")
      fi
    fi
    if ! allowed "$from" "$to" "$inc"; then
      hits+=("$f:$ln: #include \"$inc\": $from may not include $to")
    fi
  done < <(awk '
    match($0, /^[ \t]*#[ \t]*include[ \t]*["<][^">]+[">]/) {
      s = substr($0, RSTART, RLENGTH)
      sub(/^[ \t]*#[ \t]*include[ \t]*/, "", s)
      kind = substr(s, 1, 1) == "<" ? "<" : "\""
      printf "%d\t%s\t%s\n", FNR, kind, substr(s, 2, length(s) - 2)
    }' "$f")
done

if ((${#hits[@]} > 0)); then
  printf '%s\n' "${hits[@]}"
  echo "check-layers: ${#hits[@]} include(s) against the floors (scripts/check-layers.sh header)"
  exit 1
fi
echo "check-layers: ok (${#files[@]} files)"
