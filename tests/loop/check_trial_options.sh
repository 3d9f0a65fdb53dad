#!/usr/bin/env bash
# hyq-trial refuses bad options with exit status 2 and a message; the same seed gives the same
# result twice (determinism); the HAL mem backend (the default without --log) and LCM
# (--transport lcm) give the same trial; --stop-settled ends a step-up early with the whole
# run's verdict; the LCM log has every channel and lcm-logplayer accepts it.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/trial_lib.sh"
need_trial
rc=0
for bad in "--speed fast" "--reflex maybe" "--obstacle-height -1" "--bogus" "--seed -3" \
           "--duration 0" "--stop-settled 0.1" "--stop-settled 2 --obstacle-height 0" \
           "--transport udp" "--transport mem --log $tmp/never.log"; do
  # shellcheck disable=SC2086
  $RUN "$TRIAL" $bad > /dev/null 2> "$tmp/err"; st=$?
  if [[ $st -ne 2 || ! -s $tmp/err ]]; then
    bad "'$bad' gave exit $st"
  fi
done
a=$($RUN "$TRIAL" --quiet --obstacle-height 0 --duration 3 --seed 5 | tail -n 1)
b=$($RUN "$TRIAL" --quiet --obstacle-height 0 --duration 3 --seed 5 | tail -n 1)
trial_same "same seed, the same result (determinism)" "$a" "$b" wall_time_s || rc=1
# The same step-up trial (contacts, reflexes, touchdowns) through the mailbox and over LCM.
mem=$($RUN "$TRIAL" --quiet --duration 6 --seed 3 | tail -n 1)
lcm=$($RUN "$TRIAL" --quiet --duration 6 --seed 3 --transport lcm | tail -n 1)
json_expect "transport recorded: mem" "$mem" 'd["transport"] == "mem"'
json_expect "transport recorded: lcm" "$lcm" 'd["transport"] == "lcm"'
trial_same "mem and LCM transports: the same trial" "$mem" "$lcm" wall_time_s transport || rc=1
# --stop-settled: the same verdict as a run of the whole --duration, sooner: S s after the
# verdict became success (which, with the walk-on, is 10 s into the operator's trot back).
full=$($RUN "$TRIAL" --quiet --seed 4 --duration 40 | tail -n 1)
early=$($RUN "$TRIAL" --quiet --seed 4 --duration 40 --stop-settled 2 | tail -n 1)
python3 - "$full" "$early" <<'PY' || rc=1
import json, sys
f, e = json.loads(sys.argv[1]), json.loads(sys.argv[2])
walk_end = e["walk_on"]["back_t_s"] + e["walk_on"]["duration_s"]
ok = (f["success"] and e["success"] and e["stopped_settled"] and "stopped_settled" not in f
      and f["sim_time_s"] >= 39.9 and e["sim_time_s"] < f["sim_time_s"] - 2.0
      and abs(e["sim_time_s"] - (walk_end + 2.0)) < 0.05)
print("stop-settled: whole %.2f s, early %.2f s (walked on at %.2f s): %s"
      % (f["sim_time_s"], e["sim_time_s"], walk_end, "ok" if ok else "FAIL"))
sys.exit(0 if ok else 1)
PY
# The default: a step-up ends with its verdict (the walk-on).
dflt=$($RUN "$TRIAL" --quiet --seed 4 | tail -n 1)
json_expect "default: ends when it has walked on" "$dflt" \
  'd["walk_on"]["done"] and abs(d["sim_time_s"] - d["walk_on"]["back_t_s"] - d["walk_on"]["duration_s"]) < 0.01'
log=$tmp/trial.lcmlog
$RUN "$TRIAL" --quiet --obstacle-height 0 --duration 1.5 --log "$log" > /dev/null || rc=1
# messages per channel, by liblcm's own eventlog reader
"$HELPERS/lcmlog-tool" count "$log" > "$tmp/count" || bad "lcmlog-tool count"
for ch in HYQ_STATE HYQ_CMD HYQ_STATUS HYQ_EVENT HYQ_SIM_TRUTH; do
  (( $(awk -v c="$ch" '$1 == c {print $2}' "$tmp/count") > 0 )) 2>/dev/null || bad "$ch not in the log"
done
if command -v lcm-logplayer > /dev/null; then
  run_timeout 20 lcm-logplayer --speed=100 --lcm-url=memq:// "$log" > /dev/null 2>&1 || bad "lcm-logplayer"
fi
(( rc == 0 )) || failed=1
check_done "options, determinism, log"
