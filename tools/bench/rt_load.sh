#!/usr/bin/env bash
# Realtime under load (issue 27; docs/reliability.md rows 15b, 15c): tests/hal/check_hostile.sh's
#   stress-trot  a 60 s realtime trot (hyq-sim --realtime, hyqctl) under stress-ng --cpu N
#                (N = cores), RT_LOAD_TROTS times (default 3): no fall, no lost stream, no safe
#                state; the controller's tick latency p99 and max;
#   stress-kill  hyq-sim killed (SIGKILL) during a realtime trot under the same load,
#                RT_LOAD_KILLS times (default 10): the safe state within 60 ms of the last state.
# Prints each run's line and a summary (median and max of the kill-to-safe times); exit 1 if any
# run failed. `make bench` runs it; it needs stress-ng (tools/deps.sh build), multicast on lo and
# the right to SCHED_FIFO (root), else it says what is missing and skips.
set -u
here=$(cd "$(dirname "$0")/../.." && pwd)
trots=${RT_LOAD_TROTS:-3} kills=${RT_LOAD_KILLS:-10}
if ! command -v stress-ng >/dev/null; then
  echo "rt-load: skipped: stress-ng is not installed (tools/deps.sh build)"; exit 0
fi
if ! chrt -f 1 true 2>/dev/null; then
  echo "rt-load: skipped: no SCHED_FIFO here (hyq-sim and hyqctl would run as normal processes)"; exit 0
fi
run() { HOSTILE_CASES=$1 HELPERS=${HELPERS:-$O/tests/helpers} bash "$here/tests/hal/check_hostile.sh" 2>&1; }
bad=0 ok_trot=0 ms=()
for ((i = 1; i <= trots; i++)); do
  out=$(run stress-trot)
  if grep -q "^SKIP" <<<"$out"; then echo "rt-load: $(grep -m1 '^SKIP' <<<"$out")"; exit 0; fi
  if line=$(grep -m1 "^ok: stress-trot" <<<"$out"); then
    ok_trot=$((ok_trot + 1)); echo "trot $i: ${line#ok: stress-trot: }"
  else
    bad=1; echo "trot $i: $(grep -m1 -E 'FAIL' <<<"$out")"
  fi
done
for ((i = 1; i <= kills; i++)); do
  out=$(run stress-kill)
  if line=$(grep -m1 "^ok: stress-kill" <<<"$out"); then
    ms+=("$(sed -n 's/.*safe \([0-9.]*\) ms after.*/\1/p' <<<"$line")")
  else
    bad=1; echo "kill $i: $(grep -m1 -E 'FAIL' <<<"$out")"
    ms+=("$(sed -n "s/.*safe \([0-9.]*\) ms after.*/\1/p" <<<"$out" | head -n 1)")
  fi
done
sorted=$(printf '%s\n' "${ms[@]}" | grep . | sort -g)
n=$(grep -c . <<<"$sorted")
ok_kill=$(awk '$1 <= 60' <<<"$sorted" | grep -c .)
med=$(awk -v n="$n" 'NR == int((n + 1) / 2) {print}' <<<"$sorted")
echo "rt-load: $ok_trot of $trots trots of 60 s under stress-ng --cpu $(nproc) without a fall or a lost stream;" \
  "SIGKILL of hyq-sim: safe within 60 ms $ok_kill of $kills times (median ${med:-?} ms, max $(tail -n 1 <<<"$sorted") ms)"
((bad == 0))
