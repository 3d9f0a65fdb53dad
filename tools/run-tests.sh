#!/usr/bin/env bash
# Runs cmocka test binaries: run-tests.sh "RUN-PREFIX" BIN...
# Prints each binary's cmocka output, then one summary line counting cmocka tests.
# If TEST_COUNTS is set, appends "passed failed skipped" to that file (test-all.sh sums them).
# Under CI=true a skipped test fails: CI has everything installed, so a skip hides a gap.
set -u
run=$1; shift
passed=0; failed=0; skipped=0; bad_bins=()
for t in "$@"; do
  out=$( { $run "$t"; } 2>&1 ); rc=$?
  printf '%s\n' "$out"
  p=$(printf '%s\n' "$out" | sed -n 's/^\[  PASSED  \] \([0-9]*\) test.*/\1/p' | awk '{s+=$1} END {print s+0}')
  f=$(printf '%s\n' "$out" | sed -n 's/^\[  FAILED  \] \([0-9]*\) test.*/\1/p' | awk '{s+=$1} END {print s+0}')
  k=$(printf '%s\n' "$out" | sed -n 's/^\[  SKIPPED \] \([0-9]*\) test.*/\1/p' | awk '{s+=$1} END {print s+0}')
  skipped=$((skipped + k))
  # A binary that crashed or failed without a cmocka summary still counts as one failure.
  if (( rc != 0 && f == 0 )); then f=1; fi
  passed=$((passed + p)); failed=$((failed + f))
  (( rc != 0 )) && bad_bins+=("$(basename "$t") (exit $rc)")
done
if [[ ${CI:-} == true ]] && (( skipped )); then
  echo "unit: $skipped skipped under CI=true: counted as failed"
  failed=$((failed + skipped)); bad_bins+=("$skipped skipped")
fi
(( ${#bad_bins[@]} )) && echo "failing binaries: ${bad_bins[*]}"
echo "unit: $passed passed, $failed failed, $skipped skipped"
[[ -n ${TEST_COUNTS:-} ]] && echo "$passed $failed $skipped" >> "$TEST_COUNTS"
(( failed == 0 ))
