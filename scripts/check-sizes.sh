#!/usr/bin/env bash
# check-sizes.sh: rooms of a size one can hold. Lists every probe-path source
# file (scripts/probe-path.sh) longer than 700 lines, every function in one
# longer than 100 lines and every header opening with more than 20 comment
# lines, and exits 1 if there is any; 0 when there is
# none, 77 (ctest: skipped) outside a git work tree, 2 when it cannot check
# (no Universal Ctags: scripts/setup.sh installs it). ctest runs it as
# house.sizes. Fix a hit by splitting the function into named steps (or the
# file into the concepts it holds), not by raising the limits.
#
# A function's length is from the line of its name to its closing brace, as
# Universal Ctags finds them (its C++ parser: free functions, members,
# templates, lambdas; a lambda counts inside its function too). Limits:
# MAX_FILE_LINES / MAX_FUNCTION_LINES in the environment override 700 / 100
# (to look, not to commit).
set -uo pipefail
cd "$(dirname "$0")/.." || exit 2
if ! git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  echo "check-sizes: not a git work tree, skipped"
  exit 77
fi
if ! ctags --version 2>/dev/null | grep -q 'Universal Ctags'; then
  echo "check-sizes: needs Universal Ctags (Debian: universal-ctags; scripts/setup.sh installs it)"
  exit 2
fi
max_file=${MAX_FILE_LINES:-700}
max_fn=${MAX_FUNCTION_LINES:-100}
max_header=${MAX_HEADER_COMMENT_LINES:-20}

mapfile -t files < <(scripts/probe-path.sh)
if ((${#files[@]} == 0)); then
  echo "check-sizes: no probe-path sources found"
  exit 2
fi

hits=()
for f in "${files[@]}"; do
  n=$(wc -l < "$f")
  if ((n > max_file)); then
    hits+=("$f: $n lines (file limit $max_file)")
  fi
  # A header opens with what a reader needs to use it; derivations and
  # choices go to the module README, once.
  if [[ $f == *.hpp ]]; then
    c=$(awk 'NR == 1 && /^#pragma/ { next } /^\/\// { c++; next } { exit } END { print c + 0 }' "$f")
    if ((c > max_header)); then
      hits+=("$f: opens with $c comment lines (header limit $max_header; the rest belongs in the module README)")
    fi
  fi
done

# One tag a line: name, file, line number (--excmd=number), kind, then
# key:value fields (line:, end:, and the scope as class:/namespace:/...).
tags=$(ctags -f - --sort=no --excmd=number --language-force=C++ --kinds-C++=f --fields=+ne --extras=-q \
  "${files[@]}" 2>/dev/null)
rc=$?
if [[ $rc -ne 0 ]]; then
  echo "check-sizes: ctags failed ($rc)"
  exit 2
fi
while IFS= read -r h; do
  [[ -n $h ]] && hits+=("$h")
done < <(printf '%s\n' "$tags" | awk -F'\t' -v max="$max_fn" '
  {
    name = $1; file = $2; line = 0; end = 0; scope = ""
    for (i = 4; i <= NF; i++) {
      if ($i ~ /^line:/) line = substr($i, 6) + 0
      else if ($i ~ /^end:/) end = substr($i, 5) + 0
      else if ($i ~ /^(class|struct|namespace|function|union):/) scope = substr($i, index($i, ":") + 1)
    }
    if (line == 0 || end < line) next
    n = end - line + 1
    if (n <= max) next
    if (name ~ /^__anon/) name = "(lambda)"
    gsub(/__anon[0-9a-f]+::/, "", scope)
    gsub(/::__anon[0-9a-f]+$/, "", scope)
    printf "%s:%d: %s%s%s is %d lines (function limit %d)\n", file, line, scope, (scope == "" ? "" : "::"), name, n, max
  }' | sort -t: -k1,1 -k2,2n)

if ((${#hits[@]} > 0)); then
  printf '%s\n' "${hits[@]}"
  echo "check-sizes: ${#hits[@]} room(s) too large on the probe path; split them into named steps"
  exit 1
fi
echo "check-sizes: ok (${#files[@]} files, none over $max_file lines, no function over $max_fn, no header opening over $max_header)"
