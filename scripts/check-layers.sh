#!/usr/bin/env bash
# check-layers.sh: every #include points down or across its own floor, never
# up (DESIGN.md §2). Checks every C/C++ file git knows or would add, lists
# each include that reaches a floor it may not, and exits 1 if there is any;
# 0 when there is none, 77 (ctest: skipped) outside a git work tree. ctest
# runs it as house.layers. It also keeps the tests where tests/README.md says
# they live, and their verdicts with them (the last checks below).
#
# The floors, top to bottom, and what each may include besides the standard
# library and its own floor:
#   tests, bench   tests/, bench/, anfis/bench: everything below.
#   tools          tools/ (the programs; tools/common): host and below.
#   host/board     the board on the host, host links: host/io and below.
#   host/io        host file formats: firmware, comms, fusion, drivers,
#                  anfis, mathf, hal and the host-side backends (hal/sim,
#                  hal/linux, hal/trace).
#   firmware/mcu   the Cortex-M4 image's entry point: firmware and below,
#                  and the backends it runs on, hal/cortexm and hal/sim
#                  (under qemu the board's chips are the simulated ADIS16448s).
#   firmware       the 204.8 Hz loop, the surface link: comms, fusion,
#                  drivers, anfis, mathf, hal. No backend: nothing below the
#                  image's entry point knows which backend runs it.
#   comms          frames, messages, Modbus, CAN: hal, mathf.
#   fusion         the algorithms: anfis, mathf. Never hal/ or a driver:
#                  fusion takes samples in SI units and returns estimates.
#   drivers        the chip: hal, mathf.
#   hal backends   hal/cortexm, hal/sim, hal/linux, hal/trace: hal, mathf.
#                  They implement the interfaces beside the stack, on the
#                  hal floor; only entry points (firmware/mcu, host, tools,
#                  tests) include them. hal/cortexm and hal/sim build into
#                  the M4 image; hal/linux and hal/trace are host-only.
#                  One exception: hal/sim may include adis16448/registers.hpp
#                  (the simulated chip answers in the datasheet's registers).
#   hal            the interfaces (hal/include, hal/status.cpp): nothing.
#   anfis          inference: mathf.      mathf   float maths: nothing.
# So the probe path (mathf, anfis, hal, drivers, fusion, comms, firmware)
# never includes host/ or tools/. Nor does it include a host-only library
# (CLI11, toml++, GoogleTest, Google Benchmark, nlohmann/json, libgpiod,
# libmodbus, zlib, fuzzylite); of the hal floor, hal/linux, hal/trace and
# hal/sim may (host-side code; hal/sim's files that the M4 image compiles
# are built by the cross build anyway).
#
# An include is placed by the file it names: beside the including file,
# else under an include/ directory git knows ("probe/csv.hpp" is
# host/io/include/probe/csv.hpp), else the end of a path git knows; a
# "..." include found nowhere is reported (unresolved).
set -uo pipefail
cd "$(dirname "$0")/.." || exit 2
if ! git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  echo "check-layers: not a git work tree, skipped"
  exit 77
fi
mapfile -t all_files < <(git ls-files --cached --others --exclude-standard | sort -u)
files=()
declare -A by_include=()
for f in "${all_files[@]}"; do
  [[ -f $f ]] || continue
  [[ $f =~ \.(c|cc|cpp|cxx|h|hh|hpp|hxx|inc|ipp|tpp)$ ]] || continue
  files+=("$f")
  if [[ $f == */include/* ]]; then
    by_include[${f##*/include/}]=$f
  fi
done
if ((${#files[@]} == 0)); then
  echo "check-layers: no C/C++ sources found"
  exit 2
fi

# The floor of repository path $1, into $floor.
floor_of() {
  case $1 in
    tests/* | bench/* | anfis/bench/*) floor=tests ;;
    tools/* | anfis/training/*) floor=tools ;;
    host/board/*) floor=host/board ;;
    host/io/*) floor=host/io ;;
    firmware/mcu/*) floor=firmware/mcu ;;
    firmware/*) floor=firmware ;;
    comms/*) floor=comms ;;
    fusion/*) floor=fusion ;;
    drivers/*) floor=drivers ;;
    hal/sim/*) floor=hal/sim ;;
    hal/linux/*) floor=hal/linux ;;
    hal/trace/*) floor=hal/trace ;;
    hal/cortexm/*) floor=hal/cortexm ;;
    hal/*) floor=hal ;;
    anfis/*) floor=anfis ;;
    mathf/*) floor=mathf ;;
    *) floor=other ;;
  esac
}

# What each floor may include, besides itself.
probe='firmware comms fusion drivers anfis mathf hal'
declare -A may=(
  [tests]="tools host/board host/io firmware/mcu $probe hal/sim hal/linux hal/trace hal/cortexm"
  [tools]="host/board host/io $probe hal/sim hal/linux hal/trace"
  [host/board]="host/io $probe hal/sim hal/linux hal/trace"
  [host/io]="$probe hal/sim hal/linux hal/trace"
  [firmware/mcu]="$probe hal/cortexm hal/sim"
  [firmware]="comms fusion drivers anfis mathf hal"
  [comms]="hal mathf"
  [fusion]="anfis mathf"
  [drivers]="hal mathf"
  [hal/sim]="hal mathf"
  [hal/linux]="hal mathf"
  [hal/trace]="hal mathf"
  [hal/cortexm]="hal mathf"
  [hal]=""
  [anfis]="mathf"
  [mathf]=""
)
# Floors that may use the host-only libraries.
host_side=' tests tools host/board host/io hal/sim hal/linux hal/trace '
host_libs='^(CLI/|toml\+\+/|toml\.hpp|gtest/|gmock/|benchmark/|nlohmann/|gpiod\.h|gpiod\.hpp|modbus\.h|modbus/|zlib\.h|fl/)'

hits=()
for f in "${files[@]}"; do
  floor_of "$f"
  from=$floor
  [[ $from == other ]] && continue
  dir=$(dirname "$f")
  while IFS=$'\t' read -r ln kind inc; do
    [[ -z $inc ]] && continue
    target=
    if [[ $kind == '"' && -f $dir/$inc ]]; then
      target=$dir/$inc
    elif [[ -n ${by_include[$inc]:-} ]]; then
      target=${by_include[$inc]}
    elif [[ $kind == '<' ]]; then
      if [[ $inc =~ $host_libs && $host_side != *" $from "* ]]; then
        hits+=("$f:$ln: #include <$inc>: a host-only library on the probe path ($from)")
      fi
      continue
    else
      for g in "${all_files[@]}"; do
        if [[ $g == */"$inc" ]]; then
          target=$g
          break
        fi
      done
      if [[ -z $target ]]; then
        hits+=("$f:$ln: #include \"$inc\": unresolved (not beside the file, not a path git knows)")
        continue
      fi
    fi
    floor_of "$target"
    to=$floor
    [[ $to == "$from" ]] && continue
    [[ " ${may[$from]} " == *" $to "* ]] && continue
    [[ $from == hal/sim && $inc == adis16448/registers.hpp ]] && continue
    hits+=("$f:$ln: #include \"$inc\": $from may not include $to ($target)")
  done < <(awk '
    match($0, /^[ \t]*#[ \t]*include[ \t]*["<][^">]+[">]/) {
      s = substr($0, RSTART, RLENGTH)
      sub(/^[ \t]*#[ \t]*include[ \t]*/, "", s)
      kind = substr(s, 1, 1) == "<" ? "<" : "\""
      printf "%d\t%s\t%s\n", FNR, kind, substr(s, 2, length(s) - 2)
    }' "$f")
done

# Where the tests live (tests/README.md): under tests/ only, each at the path
# of what it tests, tests/<module>/ or tests/<module>/<part>/, or in one of
# the folders every suite shares. Listed: a folder named tests or test below
# a source folder; a test's file in a source folder (test_*, *_test.*, an
# expected output: *expected*), outside tests/, bench/ and scripts/; a top folder of tests/ that is neither a source module (a
# top folder holding C/C++ files) nor a shared one; a folder
# tests/<module>/<part>/ whose part is neither a folder of the module nor the
# name of one of its source files (fusion/slf.cpp: tests/fusion/slf/).
shared=' common data golden fuzz soak hil '
declare -A module=() part_of=() test_top=() test_part=() nested=()
for f in "${all_files[@]}"; do
  [[ -f $f ]] || continue
  IFS=/ read -ra p <<<"$f"
  n=${#p[@]}
  if [[ ${p[0]} == tests ]]; then
    ((n >= 3)) && test_top[${p[1]}]=1
    ((n >= 4)) && test_part[${p[1]}/${p[2]}]=1
    continue
  fi
  leaf=${p[n - 1]}
  if [[ ${p[0]} != bench && ${p[0]} != scripts && $leaf =~ ^test_|_test\.|expected ]]; then
    hits+=("$f: a test's file inside a source folder (its place: tests/${f%/*}/)")
  fi
  for ((i = 1; i < n - 1; ++i)); do
    part_of[${p[0]}/${p[i]}]=1
    if [[ ${p[i]} == tests || ${p[i]} == test ]]; then
      nested[$(IFS=/; echo "${p[*]:0:i+1}")]=1
    fi
  done
  if [[ $f =~ \.(c|cc|cpp|cxx|h|hh|hpp|hxx|inc|ipp|tpp)$ ]]; then
    module[${p[0]}]=1
    leaf=${p[n - 1]}
    part_of[${p[0]}/${leaf%.*}]=1
  fi
done
for d in "${!nested[@]}"; do
  hits+=("$d/: tests inside a source folder (their place: tests/${d%/*}/)")
done
for t in "${!test_top[@]}"; do
  [[ $shared == *" $t "* || -n ${module[$t]:-} ]] && continue
  hits+=("tests/$t/: neither a source module nor a folder the suites share ($shared)")
done
for t in "${!test_part[@]}"; do
  m=${t%%/*}
  [[ $shared == *" $m "* || -z ${module[$m]:-} || -n ${part_of[$t]:-} ]] && continue
  hits+=("tests/$t/: $m has no folder or source file ${t#*/}")
done

# A test's verdict in a source file outside tests/, bench/ and anfis/bench:
# a string that says PASS or FAIL, or opens a check's line ("ok   "). Code
# on the source floors reports what happened; judging it is a test's work,
# and a program that judges is a test whatever its file is called.
for f in "${files[@]}"; do
  floor_of "$f"
  [[ $floor == tests || $floor == other ]] && continue
  while IFS=: read -r ln _; do
    hits+=("$f:$ln: a test's verdict (PASS, FAIL, \"ok   \") in a source file (its place: tests/${f%/*}/)")
  done < <(grep -n -E '"[^"]*\<(PASS|FAIL)\>|"ok   ' "$f")
done

if ((${#hits[@]} > 0)); then
  printf '%s\n' "${hits[@]}"
  echo "check-layers: ${#hits[@]} include(s) against the floors or tests out of place (scripts/check-layers.sh header)"
  exit 1
fi
echo "check-layers: ok (${#files[@]} files)"
