#!/usr/bin/env bash
# Runs integration checks (scripts that exit 0 on success): run-checks.sh SCRIPT...
# Each runs from the top of the tree with O, BIN and RUN in the environment. A check that
# needs something this machine lacks prints "SKIP: why" and exits 77 (counted, not failed;
# under CI=true a skip fails: make test installs everything CI needs, so a skip hides a gap).
set -u
passed=0; failed=0; skipped=0; failures=()
for c in "$@"; do
  name=${c#"$PWD/"}
  echo "== check $name"
  start=$(date +%s.%N)
  bash "$c"; rc=$?
  dt=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", b - a}')
  case $rc in
    0) passed=$((passed + 1)); echo "== ok   $name (${dt} s)";;
    77) skipped=$((skipped + 1))
        if [[ ${CI:-} == true ]]; then
          failed=$((failed + 1)); failures+=("$name (skipped under CI=true)"); echo "== FAIL $name (skipped under CI=true)"
        else echo "== skip $name"; fi;;
    *) failed=$((failed + 1)); failures+=("$name"); echo "== FAIL $name (exit $rc, ${dt} s)";;
  esac
done
(( ${#failures[@]} )) && echo "failed checks: ${failures[*]}"
echo "integration: $passed passed, $failed failed, $skipped skipped"
[[ -n ${TEST_COUNTS:-} ]] && echo "$passed $failed $skipped" >> "$TEST_COUNTS"
(( failed == 0 ))
