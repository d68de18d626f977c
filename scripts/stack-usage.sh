#!/usr/bin/env bash
# stack-usage.sh [BUILD_DIR] [--elf ELF] [--limit BYTES] [--summary]
#
# Worst-case stack call chains of a Cortex-M4F image (default
# BUILD_DIR/bin/probe-m4.elf, BUILD_DIR default build/cortex-m4) from the
# compiler's static stack data: the per-object call graphs and frame sizes
# that -fcallgraph-info=su writes beside every object (<obj>.ci, VCG; the
# build turns it on with PROBE_STACK_USAGE, top-level CMakeLists.txt).
#
# Which code is in the image, and which copy of a COMDAT/weak function, comes
# from the link map (ELF.map): a function's frame is read from the .ci of the
# object whose section was linked. The graph is the union of the .ci edges
# and the direct branches (bl, b.w tail calls) in arm-none-eabi-objdump -d of
# the image, so calls the .ci cannot show (inline asm: HardFault_Handler's
# `b cortexm_hard_fault_report`; the compiler's libcalls such as
# __aeabi_d2f or memcpy) are still followed. Roots: every distinct handler
# in the vector table (.isr_vector).
#
# Rules (hal/cortexm/README.md, "Static stack analysis"):
# - indirect calls (.ci __indirect_call edges, blx/bx through a register)
#   are bounded by the worst chain of any address-taken function: one whose
#   address (| 1, Thumb) appears as an aligned word in .text (literal pools,
#   vtables, rodata), .data or .init_array. Nested indirect calls inside that
#   bound are counted again the same way; a cycle through it is reported as
#   possible recursion. The chain ignoring indirect calls is printed too.
# - recursion: each cycle is reported; the chain counts one trip round it.
# - dynamic stack (`dynamic`, `dynamic,bounded`): the function is flagged;
#   its static part is counted.
# - functions without stack data (newlib, libgcc, libstdc++ objects have no
#   .ci) count 0 and are listed with the frame their prologue sets up
#   (push/vpush/sub sp): an estimate, left out of the headline chain and
#   counted in a second set of totals ("counting library prologues").
# - an exception handler's chain starts with the hardware's exception frame:
#   108 B (26 words with the FP context, FPCA is set in this image, plus the
#   4 B alignment pad). The nested bound is thread + one configurable-priority
#   handler (all at priority 0: they cannot preempt each other) + HardFault
#   + NMI.
#
# --limit BYTES: exit 1 if the chain from Reset_Handler, the nested bound or
#   the nested bound counting library prologues exceeds BYTES (firmware/mcu:
#   the image's STACK_SIZE).
# --summary: print only worst_bytes=N, nested_bytes=N, prologue_worst_bytes=N,
#   prologue_nested_bytes=N and worst_chain=... (the chain from Reset_Handler).
# --from FUNC: also print the worst chain from FUNC (mangled or short name).
# Exit status: 0, 1 over --limit, 2 no usable data.
# Needs bash, awk (POSIX; mawk is enough) and binutils (arm-none-eabi-objdump).
set -euo pipefail

build_dir=build/cortex-m4
elf="" limit="" summary=0 from=""
while (($#)); do
  case "$1" in
    --elf) elf=$2; shift 2 ;;
    --limit) limit=$2; shift 2 ;;
    --summary) summary=1; shift ;;
    --from) from=$2; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    -*) echo "stack-usage.sh: unknown option $1" >&2; exit 2 ;;
    *) build_dir=$1; shift ;;
  esac
done
fail() { echo "stack-usage.sh: $*" >&2; exit 2; }
[[ -n "$elf" ]] || elf=$build_dir/bin/probe-m4.elf
[[ -f "$elf" ]] || fail "$elf not found (build the image first)"
map=$elf.map
[[ -f "$map" ]] || fail "$map not found (cortexm_add_image links with -Map)"
[[ -z "$limit" || "$limit" =~ ^(0x[0-9a-fA-F]+|[0-9]+)$ ]] || fail "--limit wants a number of bytes"
[[ -n "$limit" ]] && limit=$((limit))
objdump=${OBJDUMP:-arm-none-eabi-objdump}
cxxfilt=${CXXFILT:-arm-none-eabi-c++filt}
command -v "$objdump" >/dev/null || fail "$objdump not found"
command -v "$cxxfilt" >/dev/null || cxxfilt="cat"

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# The linker runs in the build directory: objects in the map are relative
# to it (or absolute, for the toolchain's libraries).
link_dir=$build_dir
[[ -f "$link_dir/CMakeCache.txt" ]] || link_dir=$(dirname "$(dirname "$elf")")

# --- input sections of .text: start size section object ----------------------
awk '
  /^Linker script and memory map/ { on = 1; next }
  !on { next }
  /^ \.text/ {
    name = $1
    if (NF >= 4 && $2 ~ /^0x/) { emit(name, $2, $3, $4); name = "" }
    next
  }
  name != "" && $1 ~ /^0x/ && NF == 3 { emit(name, $1, $2, $3); name = ""; next }
  { name = "" }
  function emit(sec, a, s, obj) { if (s != "0x0") print substr(a, 3), substr(s, 3), sec, obj }
' "$map" >"$tmp/secs"
[[ -s "$tmp/secs" ]] || fail "no .text input sections in $map"

# --- the .ci of each linked object of ours ------------------------------------
: >"$tmp/cimap"
missing_ci=""
stale_ci=""
while read -r obj; do
  case "$obj" in
    /*) continue ;;  # toolchain libraries: no stack data
    *.a\(*\))
      lib=${obj%%(*}; member=${obj#*(}; member=${member%)}
      libdir=$(dirname "$lib"); libname=$(basename "$lib" .a); libname=${libname#lib}
      ci=$(find "$link_dir/$libdir/CMakeFiles/$libname.dir" -name "${member%.obj}.ci" 2>/dev/null | head -n 2)
      [[ $(wc -l <<<"$ci") -le 1 ]] || fail "two .ci files for $obj: $ci"
      objfile=${ci%.ci}.obj ;;
    *) ci=$link_dir/${obj%.obj}.ci; objfile=$link_dir/$obj ;;
  esac
  if [[ -z "$ci" || ! -f "$ci" ]]; then
    missing_ci+=" $obj"
    continue
  fi
  # The .ci is written by cc1plus before the assembler writes the object: an
  # object much newer than its .ci was rebuilt without the flag.
  if [[ -f "$objfile" ]] && (($(stat -c %Y "$objfile") > $(stat -c %Y "$ci") + 60)); then
    stale_ci+=" $obj"
  fi
  printf '%s\t%s\n' "$obj" "$ci" >>"$tmp/cimap"
done < <(awk '{ print $4 }' "$tmp/secs" | sort -u)
[[ -z "$stale_ci" ]] || fail "stale .ci (object rebuilt without PROBE_STACK_USAGE?):$stale_ci"
[[ -s "$tmp/cimap" ]] || fail "no .ci files beside the objects of $elf (configure with -DPROBE_STACK_USAGE=ON)"

# --- the image: function symbols, disassembly, data words, vector table -------
"$objdump" -t "$elf" | awk '/ F \.text/' >"$tmp/syms"
"$objdump" -d --no-show-raw-insn "$elf" >"$tmp/dis"
data_secs=""
for s in .text .data .init_array .preinit_array .fini_array; do
  if "$objdump" -h "$elf" | awk -v s="$s" '$2 == s { f = 1 } END { exit !f }'; then
    data_secs+=" -j $s"
  fi
done
# shellcheck disable=SC2086
"$objdump" -s $data_secs "$elf" >"$tmp/words"
"$objdump" -s -j .isr_vector "$elf" >"$tmp/vectors"

# --- the analysis -------------------------------------------------------------
rc=0
TMPDIR_SU=$tmp awk -v summary="$summary" -v limit="$limit" -v missing_ci="$missing_ci" -v cxxfilt="$cxxfilt" \
    -v elf="$elf" -v from="$from" -f - \
    part=secs "$tmp/secs" part=cimap "$tmp/cimap" part=syms "$tmp/syms" \
    part=dis "$tmp/dis" part=words "$tmp/words" part=vec "$tmp/vectors" <<'AWK' >"$tmp/report" || rc=$?
function hex(s,    i, n, c) {
  n = 0; s = tolower(s)
  for (i = 1; i <= length(s); i++) {
    c = index("0123456789abcdef", substr(s, i, 1))
    if (c == 0) break
    n = n * 16 + c - 1
  }
  return n
}
function strip_file(t,    i) {  # local functions: "path/file.cpp:name"
  i = index(t, ":"); while (i > 0) { t = substr(t, i + 1); i = index(t, ":") }
  return t
}
# The input section (index) holding address a, by binary search.
function sec_at(a,    lo, hi, mid) {
  lo = 1; hi = nsec
  while (lo <= hi) {
    mid = int((lo + hi) / 2)
    if (a < sec_lo[mid]) hi = mid - 1
    else if (a >= sec_hi[mid]) lo = mid + 1
    else return mid
  }
  return 0
}
# The function (disassembly header) holding address a.
function fn_at(a,    lo, hi, mid) {
  lo = 1; hi = nhdr
  if (nhdr == 0 || a < hdr[1]) return -1
  while (lo < hi) {
    mid = int((lo + hi + 1) / 2)
    if (hdr[mid] <= a) lo = mid; else hi = mid - 1
  }
  return hdr[lo]
}
# A name from a .ci of object obj -> the function's address in the image, or
# -1: a local of that object first, then the global symbol.
function resolve(name, obj,    n, k, list, s, g) {
  name = strip_file(name)
  if (!(name in addrs)) return -1
  n = split(addrs[name], list, " "); g = -1
  for (k = 1; k <= n; k++) {
    s = sec_at(list[k] + 0)
    if (s && sec_obj[s] == obj) return fn_at(list[k] + 0)
    if ((name SUBSEP list[k]) in global) g = list[k] + 0
  }
  return g < 0 ? -1 : fn_at(g)
}
function add_edge(a, b) {
  if (a == b || b < 0 || ((a SUBSEP b) in edge)) return
  edge[a, b] = 1
  succ[a] = succ[a] " " b
}

part == "secs" {
  nsec++; sec_lo[nsec] = hex($1); sec_hi[nsec] = sec_lo[nsec] + hex($2); sec_obj[nsec] = $4
  next
}
part == "cimap" {
  split($0, f, "\t"); obj = f[1]; ci = f[2]; nci++
  while ((getline line < ci) > 0) {
    if (line ~ /^node: \{ title: "/) {
      t = line; sub(/^node: \{ title: "/, "", t); sub(/".*/, "", t); t = strip_file(t)
      if (match(line, /\\n[0-9]+ bytes \([a-z,]+\)/)) {
        s = substr(line, RSTART + 2, RLENGTH - 2)
        q = s; sub(/^[0-9]+ bytes \(/, "", q); sub(/\)$/, "", q)
        ci_frame[obj, t] = s + 0; ci_qual[obj, t] = q
      }
    } else if (line ~ /^edge: \{ sourcename: "/) {
      s = line; sub(/^edge: \{ sourcename: "/, "", s); t = s
      sub(/".*/, "", s); sub(/^[^"]*" targetname: "/, "", t); sub(/".*/, "", t)
      ne++; e_obj[ne] = obj; e_src[ne] = s; e_dst[ne] = t
    }
  }
  close(ci)
  next
}
part == "syms" {
  a = hex($1); name = $NF
  addrs[name] = addrs[name] " " a
  if (substr($0, 10, 1) != "l") global[name, a] = 1
  names_at[a] = names_at[a] " " name
  next
}
part == "dis" {
  if ($0 ~ /^[0-9a-f]+ <.*>:$/) {
    cur = hex($1); nhdr++; hdr[nhdr] = cur
    nm = $0; sub(/^[0-9a-f]+ </, "", nm); sub(/>:$/, "", nm); hdr_name[cur] = nm
    ninsn = 0; pro[cur] = 0; got_push = got_vpush = got_sub = 0
    next
  }
  if (nhdr == 0 || $0 !~ /^ +[0-9a-f]+:\t/) next
  n = split($0, f, "\t"); op = f[2]; arg = (n >= 3) ? f[3] : ""
  sub(/ *@.*/, "", arg); sub(/[ \t]+$/, "", op)
  if (op == "" || op ~ /^\./) next
  # Prologue estimate for functions without stack data: the first push,
  # vpush and sub sp within the first 32 instructions (shrink-wrapped code
  # may test and return before its prologue).
  if (++ninsn <= 32) {
    if (op ~ /^(push|stmdb)/ && (op ~ /^push/ || arg ~ /^sp!/)) { if (!got_push++) pro[cur] += 4 * regs(arg) }
    else if (op ~ /^vpush/) { if (!got_vpush++) pro[cur] += 4 * regs(arg) }
    else if (op ~ /^subw?(\.w)?$/ && arg ~ /^sp, (sp, )?#[0-9]+$/) { if (!got_sub++) { x = arg; sub(/.*#/, "", x); pro[cur] += x } }
  }
  if (op ~ /^b(l|eq|ne|cs|hs|cc|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le|al)?(\.[wn])?$/ && arg ~ /^[0-9a-f]+ </) {
    split(arg, g, " "); nraw++; raw_from[nraw] = cur; raw_to[nraw] = hex(g[1])
  } else if ((op ~ /^blx/ && arg !~ /^[0-9a-f]+ </) || (op ~ /^bx/ && arg != "lr")) {
    indirect[cur] = 1; ind_asm[cur] = 1
  }
  next
}
function regs(list,    n, k, parts, r, lo, hi, w) {  # "{r4, r5, lr}", "{d8-d9}", "{s16-s17}"
  sub(/^[^{]*/, "", list); gsub(/[{}]/, "", list); n = split(list, parts, ", *"); r = 0
  for (k = 1; k <= n; k++) {
    if (parts[k] ~ /-/) {
      lo = parts[k]; hi = parts[k]; sub(/-.*/, "", lo); sub(/.*-/, "", hi)
      w = (lo ~ /^d/) ? 2 : 1; gsub(/[^0-9]/, "", lo); gsub(/[^0-9]/, "", hi)
      r += (hi - lo + 1) * w
    } else r += (parts[k] ~ /^d/) ? 2 : 1
  }
  return r
}
part == "words" || part == "vec" {
  if ($0 !~ /^ [0-9a-f]+ [0-9a-f]/) next
  base = hex($1); body = substr($0, length($1) + 3, 35)
  n = split(body, g, " ")
  for (k = 1; k <= n; k++) {
    if (length(g[k]) != 8) continue
    w = hex(substr(g[k], 7, 2) substr(g[k], 5, 2) substr(g[k], 3, 2) substr(g[k], 1, 2))
    if (part == "words") { if (w % 2 == 1) word[w - 1] = 1 }
    else { idx = (base + 4 * (k - 1)) / 4; if (idx >= 1 && w != 0) vec[idx] = w - w % 2 }
  }
  next
}

function display(a,    n, list, k, best) {
  if (a == IND) return "[indirect call]"
  return short[a] != "" ? short[a] : hdr_name[a]
}
# Worst chain from a: frame(a) + the worst successor. mode 1: indirect calls
# bounded by IND, 0: ignored. Cycles are cut (one trip) and recorded.
function worst(a, mode,    list, n, k, b, w, best, bestb) {
  if ((mode SUBSEP a) in memo) return memo[mode, a]
  if ((mode SUBSEP a) in onstack) {
    if (!((mode SUBSEP a) in cyc_seen)) { cyc_seen[mode, a] = 1; cycles[mode] = cycles[mode] " " a }
    return 0
  }
  onstack[mode, a] = 1
  best = 0; bestb = ""
  if (a == IND) n = split(taken_list, list, " ")
  else n = split(succ[a], list, " ")
  for (k = 1; k <= n; k++) {
    b = list[k] + 0; w = worst(b, mode)
    if (w > best || bestb == "") { best = w; bestb = b }
  }
  if (mode >= 1 && a != IND && (a in indirect)) {
    w = worst(IND, mode)
    if (w > best || bestb == "") { best = w; bestb = IND }
  }
  delete onstack[mode, a]
  memo[mode, a] = frame_of(a, mode) + best; next_of[mode, a] = bestb
  return memo[mode, a]
}
function frame_of(a, mode) { return (a == IND) ? 0 : ((a in frame) ? frame[a] : (mode == 2 ? pro[a] : 0)) }
function chain(a, mode, prefix,    s, sep, n) {
  s = prefix; sep = (prefix == "") ? "" : " -> "; n = 0
  while (a != "" && n < 200) {
    s = s sep display(a) " (" frame_of(a, mode) ((a in frame) || a == IND ? "" : "?") ")"
    sep = " -> "; a = next_of[mode, a]; n++
  }
  return s
}
function walk(a, mode,    list, n, k) {  # everything reachable from a
  if ((mode SUBSEP a) in reach) return
  reach[mode, a] = 1
  if (a == IND) n = split(taken_list, list, " "); else n = split(succ[a], list, " ")
  for (k = 1; k <= n; k++) walk(list[k] + 0, mode)
  if (mode >= 1 && a != IND && (a in indirect)) walk(IND, mode)
}

END {
  IND = -7; EXC = 108
  # Frames: the .ci of the object whose section holds the function.
  for (i = 1; i <= nhdr; i++) {
    a = hdr[i]; s = sec_at(a); obj = s ? sec_obj[s] : ""
    split(names_at[a] " " hdr_name[a], nl, " ")
    for (k in nl) {
      if ((obj SUBSEP nl[k]) in ci_frame) {
        frame[a] = ci_frame[obj, nl[k]]; qual[a] = ci_qual[obj, nl[k]]; ci_name[a] = nl[k]
        break
      }
    }
    libobj[a] = obj
  }
  # Edges: the disassembly's direct branches to other functions...
  for (i = 1; i <= nraw; i++) {
    b = fn_at(raw_to[i]); if (b != raw_from[i]) { add_edge(raw_from[i], b); asm_edge[raw_from[i], b] = 1 }
  }
  # ... and the .ci edges of the linked copies.
  for (i = 1; i <= ne; i++) {
    a = resolve(e_src[i], e_obj[i])
    if (a < 0) continue
    if (sec_obj[sec_at(a)] != e_obj[i]) continue  # a discarded copy of a COMDAT function
    if (e_dst[i] == "__indirect_call") { indirect[a] = 1; ind_ci[a] = 1; continue }
    b = resolve(e_dst[i], e_obj[i])
    if (b < 0) { gone[strip_file(e_dst[i])] = 1; continue }
    add_edge(a, b); ci_edge[a, b] = 1
  }
  # Address-taken functions: the candidates of an indirect call.
  for (w in word) if ((w + 0) in hdr_name) { taken[w + 0] = 1; taken_list = taken_list " " w; ntaken++ }

  # Short display names: demangled, without template and parameter lists.
  for (i = 1; i <= nhdr; i++) {
    a = hdr[i]; nm = (a in ci_name) ? ci_name[a] : hdr_name[a]
    print nm > (ENVIRON["TMPDIR_SU"] "/mangled")
  }
  close(ENVIRON["TMPDIR_SU"] "/mangled")
  cmd = cxxfilt " < " ENVIRON["TMPDIR_SU"] "/mangled"
  i = 0
  while ((cmd | getline dm) > 0) {
    i++; a = hdr[i]; full[a] = dm
    s = dm; clone = ""
    if (match(s, / \[clone [^]]*\]$/)) { clone = substr(s, RSTART + 8, RLENGTH - 9); s = substr(s, 1, RSTART - 1) }
    # drop (...) and <...> groups, innermost first
    gsub(/\(anonymous namespace\)/, "{anon}", s)
    while (gsub(/\([^()]*\)/, "", s) > 0) ;
    while (gsub(/<[^<>]*>/, "", s) > 0) ;
    sub(/ const$/, "", s); sub(/^.* /, "", s)
    short[a] = s clone
  }
  close(cmd)

  # Roots: the vector table's handlers, each address once.
  vname[1] = "Reset"; vname[2] = "NMI"; vname[3] = "HardFault"; vname[4] = "MemManage"
  vname[5] = "BusFault"; vname[6] = "UsageFault"; vname[11] = "SVC"; vname[12] = "DebugMon"
  vname[14] = "PendSV"; vname[15] = "SysTick"
  for (v = 1; v < 256; v++) {
    if (!(v in vec)) continue
    a = fn_at(vec[v]); nmv = (v in vname) ? vname[v] : "IRQ" (v - 16)
    if (!(a in rootset)) { rootset[a] = nmv; nroot++; root[nroot] = a } else rootset[a] = rootset[a] "," nmv
  }
  # mode 0: indirect calls ignored; 1: bounded (the headline); 2: as 1, and
  # functions without stack data count their prologue.
  for (m = 0; m <= 2; m++) for (r = 1; r <= nroot; r++) { worst(root[r], m); walk(root[r], m) }

  reset = fn_at(vec[1]); nmi = (2 in vec) ? fn_at(vec[2]) : -1; hf = (3 in vec) ? fn_at(vec[3]) : -1
  for (m = 0; m <= 2; m++) {
    # Nested: thread + the worst configurable-priority handler + HardFault + NMI.
    cfg[m] = 0; cfg_a[m] = ""
    # Per vector: one handler may serve several (Default_Handler).
    for (v = 4; v < 256; v++) {
      if (!(v in vec)) continue
      a = fn_at(vec[v])
      if (memo[m, a] + EXC > cfg[m]) { cfg[m] = memo[m, a] + EXC; cfg_a[m] = a }
    }
    nested[m] = memo[m, reset] + cfg[m] + (hf >= 0 ? memo[m, hf] + EXC : 0) + \
      (nmi >= 0 ? memo[m, nmi] + EXC : 0)
  }
  if (!(reset in frame) || succ[reset] == "") {
    print "stack-usage: no stack data or no calls for the reset handler " hdr_name[reset] " (wrong image or map?)" > "/dev/stderr"
    exit 2
  }
  main_w = memo[1, reset]
  main_chain = chain(reset, 1, "")

  if (summary) {
    print "worst_bytes=" main_w
    print "nested_bytes=" nested[1]
    print "prologue_worst_bytes=" memo[2, reset]
    print "prologue_nested_bytes=" nested[2]
    print "worst_chain=" main_chain
    exit_code()
    exit
  }
  print "stack-usage: " elf ": " nhdr " functions, " nci " objects with .ci"
  print "stack worst chain: " main_w " B: " main_chain
  print "stack worst chain ignoring indirect calls: " memo[0, reset] " B: " chain(reset, 0, "")
  print "stack worst chain counting library prologues: " memo[2, reset] " B: " chain(reset, 2, "")
  for (r = 1; r <= nroot; r++) {
    a = root[r]; if (a == reset) continue
    print "stack worst chain from " display(a) " [" rootset[a] "]: " memo[1, a] + EXC " B: " \
      chain(a, 1, "[exception entry] (" EXC ")")
  }
  for (m = 1; m <= 2; m++) {
    printf "stack worst with nested exceptions%s: %d B = Reset_Handler %d", \
      (m == 2 ? ", counting library prologues" : ""), nested[m], memo[m, reset]
    if (cfg_a[m] != "") printf " + %s %d", display(cfg_a[m]), cfg[m]
    if (hf >= 0) printf " + %s %d", display(hf), memo[m, hf] + EXC
    if (nmi >= 0) printf " + %s %d", display(nmi), memo[m, nmi] + EXC
    print ""
  }
  # --from: the chain from any function (mangled or short name).
  if (from != "") {
    for (i = 1; i <= nhdr; i++) {
      a = hdr[i]
      if (hdr_name[a] == from || short[a] == from || ci_name[a] == from) {
        worst(a, 1); print "stack worst chain from " from ": " memo[1, a] " B: " chain(a, 1, "")
      }
    }
  }

  # Indirect calls.
  n = 0; s = ""
  for (i = 1; i <= nhdr; i++) {
    a = hdr[i]
    if ((a in indirect) && ((1 SUBSEP a) in reach)) { n++; s = s "\n  " display(a) (a in ind_ci ? "" : " (blx/bx in its code; no .ci)") }
  }
  printf "indirect calls: %d reachable functions call through a pointer (bound: the worst chain of any of %d address-taken functions", n, ntaken
  if (((1 SUBSEP IND) in memo) && next_of[1, IND] != "") printf " = %d B: %s", memo[1, IND], chain(next_of[1, IND], 1, "")
  print "):" s
  # Recursion: cycles among direct calls (mode 0), then those that only the
  # indirect-call bound closes.
  rs = ""; n = split(cycles[0], list, " ")
  for (k = 1; k <= n; k++) { seen[list[k]] = 1; rs = rs "\n  " display(list[k] + 0) }
  print "recursion (direct calls): " (rs == "" ? "none" : "cycles entered at (one trip counted):" rs)
  rs = ""; n = split(cycles[1], list, " ")
  for (k = 1; k <= n; k++) if (!(list[k] in seen)) rs = rs "\n  " display(list[k] + 0)
  print "cycles through the indirect-call bound: " (rs == "" ? "none" : "entered at (one trip counted):" rs)
  # Dynamic stack.
  s = ""
  for (i = 1; i <= nhdr; i++) {
    a = hdr[i]
    if ((a in qual) && qual[a] != "static" && ((1 SUBSEP a) in reach)) s = s "\n  " display(a) " (" qual[a] ", static part " frame[a] " B counted)"
  }
  print "dynamic stack: " (s == "" ? "none" : s)
  # Unknown: reachable code without stack data.
  n = 0; s = ""
  for (i = 1; i <= nhdr; i++) {
    a = hdr[i]
    if ((a in frame) || !((1 SUBSEP a) in reach)) continue
    n++; o = libobj[a]; sub(/^.*\//, "", o)
    s = s "\n  " display(a) " [" (o == "" ? "?" : o) "] prologue " pro[a] " B"
  }
  print "unknown (no stack data, counted 0): " n " functions:" s
  s = ""
  for (t in gone) s = s " " t
  if (s != "") print "call edges to functions not in the image (expanded inline):" s
  if (missing_ci != "") print "objects of ours without .ci:" missing_ci
  exit_code()
}
function exit_code(    m, bad) {
  if (limit == "") return
  bad = ""
  if (main_w > limit + 0) bad = bad ", worst chain " main_w " B"
  for (m = 1; m <= 2; m++) if (nested[m] > limit + 0) bad = bad ", nested" (m == 2 ? "+prologues " : " ") nested[m] " B"
  if (bad != "") { sub(/^, /, "", bad); print "stack-usage: FAIL: " bad " > limit " limit " B"; exit 1 }
  printf "stack-usage: ok: worst chain %d B, nested %d B, nested+prologues %d B <= limit %d B\n", \
    main_w, nested[1], nested[2], limit
}
AWK
cat "$tmp/report"
exit $rc
