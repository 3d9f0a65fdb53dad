#!/usr/bin/env bash
# --lcm on another URL than the sim backend's: status, events and gait commands go there, and so
# do echoes of the states read and commands written (as on the robot, for lcm-spy); the robot's
# LCM carries no status or events. (With the sim backend on the status LCM, as in the other
# checks, hyqctl does not echo: the backend's own HYQ_STATE/HYQ_CMD are already there.)
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/lcm_loop.sh"
need hyqctl hyq-gait hyq-lcm-probe
url=$(pick_url)
need_udpm "$url"
ops=$(pick_url)
[[ $ops != "$url" ]] || ops=$(pick_url)
$RUN "$HELPERS/hyq-lcm-probe" --lcm "$ops" --duration 60 >"$tmp/ops.log" 2>&1 &
opsp=$!; pids+=("$opsp")
wait_grep "$tmp/ops.log" "^listening" 10 || fail "hyq-lcm-probe on --lcm did not start"
EVENT_LOG=$tmp/ops.log start_loop --autostart --config "$conf" --lcm "$ops"
grc=0; out=$($RUN "$BIN/hyq-gait" set --speed 5 --lcm "$ops" --wait) || grc=$?
[[ $grc == 1 && $out == "refused: "*speed_m_s* ]] || fail "gait command on --lcm: '$out' ($grc)"
sleep 0.3
stop TERM "$ctl"
[[ $rc == 0 ]] || fail "hyqctl exit status $rc"
sleep 0.1
stop TERM "$opsp"
stop TERM "$probe"
o=$tmp/ops.log r=$tmp/probe.log
[[ $(kv "$o" n status) -gt 100 ]] || fail "no HYQ_STATUS on --lcm"
[[ $(kv "$o" n state) -gt 100 ]] || fail "no HYQ_STATE echo on --lcm"
[[ $(kv "$o" n cmd) -gt 100 ]] || fail "no HYQ_CMD echo on --lcm"
[[ $(kv "$o" last_all_safe cmd) == 1 ]] || fail "last echoed command not MODE_SAFE"
grep -q "^event kind=7 .*SIGTERM" "$o" || fail "no SAFE_STATE event on --lcm"
[[ $(kv "$r" n status) == 0 && $(kv "$r" events state) == 0 ]] ||
  fail "status or events on the robot's LCM"
[[ $(kv "$r" n cmd) -gt 100 && $(kv "$r" last_all_safe cmd) == 1 ]] ||
  fail "robot's LCM: commands missing or last not MODE_SAFE"
echo "ok: --lcm $ops: $(kv "$o" n status) status, $(kv "$o" n state) state and" \
  "$(kv "$o" n cmd) command echoes; robot LCM: $(kv "$r" n cmd) commands, no status"
