#!/usr/bin/env bash
# probe-path.sh: lists the C/C++ sources of the probe path (DESIGN.md §3), one
# path a line, relative to the repository root: every file git knows or
# would add (tracked, or untracked and not ignored) under mathf/, drivers/,
# fusion/, anfis/, comms/, hal/ and firmware/, except the host-only parts:
# hal/sim, hal/linux, hal/trace (backends), anfis/training and anfis/bench
# (trainer, benchmark); and except anfis/generated, the tables probe-train
# writes (their length is the model's).
# Used by check-sizes.sh; exit 77 outside a git work tree.
set -uo pipefail
cd "$(dirname "$0")/.." || exit 2
if ! git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  echo "probe-path: not a git work tree" >&2
  exit 77
fi
host_only='^(hal/sim|hal/linux|hal/trace|anfis/training|anfis/bench|anfis/generated)/'
git ls-files --cached --others --exclude-standard -- mathf drivers fusion anfis comms hal firmware |
  grep -E '\.(c|cc|cpp|cxx|h|hh|hpp|hxx|inc|ipp|tpp)$' | grep -vE "$host_only" | sort -u |
  while IFS= read -r f; do [[ -f $f ]] && printf '%s\n' "$f"; done
