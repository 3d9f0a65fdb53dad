#!/usr/bin/env bash
# Malformed LCM messages are counted and dropped, and change nothing: junk on HYQ_STATE (garbage,
# a trailing byte, another type, a NaN state far ahead in seq) and on HYQ_GAIT_CMD (garbage, a
# "stop" with a trailing byte, another type) sent to a trotting hyqctl. It keeps trotting on the
# real states, says so on HYQ_EVENT (KIND_FAULT, the backend's counts) and counts them at exit.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/lcm_loop.sh"
need hyqctl hyq-lcm-probe
url=$(pick_url)
need_udpm "$url"
start_loop --autostart --config "$conf"
sleep 0.2
for ch in HYQ_STATE HYQ_GAIT_CMD; do
  $RUN "$HELPERS/hyq-lcm-probe" --lcm "$url" --duration 0.05 --junk "$ch" >"$tmp/junk.log" 2>&1 ||
    fail "hyq-lcm-probe --junk $ch failed"
done
wait_grep "$tmp/probe.log" "^event kind=5 .*hal sim: dropped 4 malformed" 5 ||
  fail "no FAULT event counting 4 malformed states"
sleep 0.2
stop TERM "$ctl"
[[ $rc == 0 ]] || fail "hyqctl exit status $rc"
stop TERM "$probe"
l=$tmp/hyqctl.log s=$tmp/probe.log
# (the one accepted command is --autostart's start)
[[ $(ctl_val gait_accepted) == 1 && $(ctl_val gait_refused) == 0 && $(ctl_val gait_malformed) == 3 ]] ||
  fail "gait junk not counted as 3 malformed: $(grep '^hyqctl: result ' "$l")"
[[ $(ctl_val hal) == sim && $(ctl_val hal.sim.states_accepted) -gt 0 && $(ctl_val hal.states_read) -gt 0 &&
   $(ctl_val hal.sim.states_skipped) == 0 && $(ctl_val hal.malformed) == 4 && $(ctl_val hal.sim.stale) == 0 ]] ||
  fail "state junk not counted as 4 malformed (or stale states: the NaN state was taken): $(grep '^hyqctl: result ' "$l")"
! grep -q "^event kind=5 .*state stream lost" "$s" || fail "the stream was lost"
[[ $(kv "$s" running status) == 1 ]] || fail "the trot stopped (junk stop applied?)"
echo "ok: 4 malformed states and 3 malformed gait commands counted and dropped; still trotting"
