#!/usr/bin/env bash
# check-present-tense.sh: the code and its documents say what the project does
# now; its development history lives in git. Lists every line of a tracked
# file (working tree, *.csv data files excepted) that numbers a work period
# or a ticket (the word for either followed by its number, or a range of
# them, or "the behaviour before ...") and exits 1 if there is any; 0 when there is none, 77 (ctest:
# skipped) outside a git work tree. ctest runs it as house.present_tense.
# Fix a hit by saying what the code does now, or delete the line when it only
# tells history.
set -uo pipefail
cd "$(dirname "$0")/.." || exit 2
if ! git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  echo "check-present-tense: not a git work tree, skipped"
  exit 77
fi
pattern='session[s]? [0-9]|issue[s]? [0-9]|before (issue|session)|the behaviour before|behavior before|sessions? [0-9]+[-–][0-9]+'
hits=$(git grep -nIiE "$pattern" -- . ':(exclude)*.csv' ':(exclude)scripts/check-present-tense.sh')
rc=$?
if [[ $rc -gt 1 ]]; then
  echo "check-present-tense: git grep failed ($rc)"
  exit 2
fi
if [[ -n "$hits" ]]; then
  printf '%s\n' "$hits"
  echo "check-present-tense: $(printf '%s\n' "$hits" | wc -l) line(s) narrate the project's history; say what the code does now"
  exit 1
fi
echo "check-present-tense: ok"
