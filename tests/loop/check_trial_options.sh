#!/usr/bin/env bash
# hyq-trial refuses bad options with exit status 2 and a message; the same seed gives the same
# result twice (determinism); the LCM log has every channel and lcm-logplayer accepts it.
source "$(dirname "$0")/trial_lib.sh"
need_trial
rc=0
for bad in "--speed fast" "--reflex maybe" "--obstacle-height -1" "--bogus" "--seed -3" \
           "--duration 0"; do
  # shellcheck disable=SC2086
  $RUN "$TRIAL" $bad > /dev/null 2> /tmp/hyq_trial_err.$$; st=$?
  if [[ $st -ne 2 || ! -s /tmp/hyq_trial_err.$$ ]]; then
    echo "FAIL: '$bad' gave exit $st"; rc=1
  fi
done
rm -f /tmp/hyq_trial_err.$$
a=$($RUN "$TRIAL" --quiet --obstacle-height 0 --duration 3 --seed 5 | tail -n 1 | sed 's/"wall_time_s": [0-9.]*//')
b=$($RUN "$TRIAL" --quiet --obstacle-height 0 --duration 3 --seed 5 | tail -n 1 | sed 's/"wall_time_s": [0-9.]*//')
[[ "$a" == "$b" ]] || { echo "FAIL: same seed, different results"; rc=1; }
log=$(mktemp /tmp/hyq_trial_log.XXXXXX)
$RUN "$TRIAL" --quiet --obstacle-height 0 --duration 1.5 --log "$log" > /dev/null || rc=1
for ch in HYQ_STATE HYQ_CMD HYQ_STATUS HYQ_EVENT HYQ_SIM_TRUTH; do
  grep -q "$ch" "$log" || { echo "FAIL: $ch not in the log"; rc=1; }
done
if command -v lcm-logplayer > /dev/null; then
  timeout 20 lcm-logplayer --speed=100 --lcm-url=memq:// "$log" > /dev/null 2>&1 || { echo "FAIL: lcm-logplayer"; rc=1; }
fi
rm -f "$log"
[[ $rc -eq 0 ]] && echo "options, determinism, log: ok"
exit $rc
