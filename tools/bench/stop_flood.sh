#!/usr/bin/env bash
# A stop during a flood of gait commands, N times (STOP_FLOOD_N, default 10): each run is
# tests/hal/check_hostile.sh's stop-flood case (a realtime trot, 10^5 refused gait commands as
# fast as one publisher sends them, hyq-gait stop --wait inside the flood). Prints how many
# stops arrived, were answered as their own and left the robot standing; exit 1 if any did not
# (issue 27). `make bench`
# runs it; it needs multicast on lo, as the integration checks do.
set -u
n=${STOP_FLOOD_N:-10}
here=$(cd "$(dirname "$0")/../.." && pwd)
ok=0
for ((i = 1; i <= n; i++)); do
  out=$(HOSTILE_CASES=stop-flood HELPERS=${HELPERS:-$O/tests/helpers} bash "$here/tests/hal/check_hostile.sh" 2>&1)
  if grep -q "^ok: stop-flood" <<<"$out"; then
    ok=$((ok + 1))
  elif grep -qi "^skip" <<<"$out"; then
    echo "stop-flood: skipped: $(grep -i "^skip" <<<"$out" | head -n 1)"
    exit 0
  else
    echo "stop-flood run $i: $(grep -E 'FAIL|fail' <<<"$out" | head -n 1)"
  fi
done
echo "stop-flood: $ok of $n stops delivered and answered during a 10^5 gait-command flood, the robot standing after it"
((ok == n))
