#!/usr/bin/env bash
# Two processes over LCM on loopback: hyqctl --hal sim://URL --autostart and hyq-sim --lockstep
# --duration 5 on a multicast port of this run only. Passes if hyq-sim's final JSON line says the
# robot did not fall in 5 s of simulated time and trotted forward more than 0.1 m, hyqctl started
# the trot and answered every state (none skipped), and it ends in the safe state on SIGTERM
# (exit 0). Then hyqctl --cycles 1500 against hyq-sim --lockstep: exactly 1500 states read and
# answered, then the safe state by itself, exit 0 (its result line: stop=cycles).
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/lcm_loop.sh"
need hyqctl hyq-lcm-probe
[[ -x $BIN/hyq-sim ]] || skip "$BIN/hyq-sim is not built yet (sim_rig/)"
url=$(pick_url)
need_udpm "$url"
$RUN "$HELPERS/hyq-lcm-probe" --lcm "$url" --duration 120 >"$tmp/probe.log" 2>&1 &
probe=$!; pids+=("$probe")
wait_grep "$tmp/probe.log" "^listening" 10 || fail "hyq-lcm-probe did not start"
$RUN "$BIN/hyqctl" --hal "sim://$url" --autostart --config "$conf" >"$tmp/hyqctl.log" 2>&1 &
ctl=$!; pids+=("$ctl")
wait_grep "$tmp/hyqctl.log" "loop" 10 || fail "hyqctl did not start"
# The simulator waits for each answer (lockstep), so wall time does not matter; 120 s is a hang.
run_timeout 120 "$BIN/hyq-sim" --lockstep --duration 5 --lcm "$url" >"$tmp/hyq-sim.log" 2>"$tmp/hyq-sim.err"
sim_rc=$?
[[ $sim_rc == 0 ]] || fail "hyq-sim exit status $sim_rc"
stop TERM "$ctl"
[[ $rc == 0 ]] || fail "hyqctl exit status $rc after SIGTERM"
sleep 0.1
stop TERM "$probe"
json=$(tail -n 1 "$tmp/hyq-sim.log")
python3 - "$json" <<'PY' || fail "hyq-sim's result: $json"
import json, sys
r = json.loads(sys.argv[1])
# Trotting at 0.1 m/s from a stand: well over 0.1 m in 5 s (measured 0.32 m at the first trot).
ok = (r["fell"] is False and r["sim_time_s"] >= 4.99 and r["refused_joint_cmds"] == 0
      and r["distance_m"] > 0.1)
print("hyq-sim: fell=%s sim_time_s=%.3f distance_m=%.3f max pitch %.1f deg, roll %.1f deg, "
      "wall %.1f s" % (r["fell"], r["sim_time_s"], r["distance_m"], r["max_abs_pitch_deg"],
                       r["max_abs_roll_deg"], r["wall_time_s"]))
sys.exit(0 if ok else 1)
PY
s=$tmp/probe.log
# Lockstep runs at several kHz of wall time, and a listener may drop some of that flood: the
# exact count is hyqctl's (states read, above); here only that status flows.
[[ $(kv "$s" n status) -gt 2500 ]] || fail "only $(kv "$s" n status) HYQ_STATUS messages in 5 s"
grep -q "^event kind=8 .*action 1" "$s" || fail "no start (GAIT_CHANGED) event"
# Lockstep: every state the simulator sent was read and answered, none skipped. (The stream
# does end when hyq-sim exits, so a lost-stream event after that is expected, not checked.)
[[ $(ctl_val hal.states_read) -ge 4990 && $(ctl_val hal.sim.states_skipped) == 0 ]] ||
  fail "hyqctl read/skipped states: $(ctl_val hal.states_read)/$(ctl_val hal.sim.states_skipped)"
grep -q "^event kind=7 .*SIGTERM" "$s" || fail "no SAFE_STATE event on SIGTERM"
[[ $(kv "$s" last_all_safe cmd) == 1 ]] || fail "last command not MODE_SAFE"
echo "ok: 5 s lockstep over LCM, no fall, $(kv "$s" n status) status messages, safe at the end"

# --cycles: hyqctl first (a lockstep simulator waits for it), then hyq-sim; hyqctl's count is
# of ticks on new states, so the waits before the simulator's first state do not count.
url=$(pick_url)
$RUN "$BIN/hyqctl" --hal "sim://$url" --autostart --config "$conf" --no-rt --cycles 1500 \
  >"$tmp/cycles.log" 2>&1 &
ctl=$!; pids+=("$ctl")
wait_grep "$tmp/cycles.log" "loop" 10 || fail "hyqctl --cycles did not start"
sleep 0.2
run_timeout 120 "$BIN/hyq-sim" --lockstep --duration 3 --lcm "$url" --quiet \
  >"$tmp/hyq-sim2.log" 2>&1 &
sim=$!; pids+=("$sim")
for ((i = 0; i < 1200; i++)); do kill -0 "$ctl" 2>/dev/null || break; sleep 0.1; done
kill -0 "$ctl" 2>/dev/null && fail "hyqctl --cycles 1500 still running after 120 s"
stop TERM "$ctl" # already gone: its exit status
[[ $rc == 0 ]] || fail "hyqctl --cycles 1500: exit $rc"
l=$tmp/cycles.log
[[ $(ctl_val stop "$l") == cycles && $(ctl_val safe "$l") == 1 ]] ||
  fail "hyqctl --cycles 1500: not stopped by --cycles in the safe state: $(grep '^hyqctl: result ' "$l")"
[[ $(ctl_val ticks "$l") == 1500 && $(ctl_val stale_ticks "$l") == 0 ]] ||
  fail "hyqctl --cycles 1500: ticks $(ctl_val ticks "$l") ($(ctl_val stale_ticks "$l") stale)"
[[ $(ctl_val hal.states_read "$l") == 1500 && $(ctl_val hal.sim.states_skipped "$l") == 0 ]] ||
  fail "hyqctl --cycles 1500: states read/skipped $(ctl_val hal.states_read "$l")/$(ctl_val hal.sim.states_skipped "$l")"
stop TERM "$sim"
echo "ok: --cycles 1500 in lockstep: 1500 states read and answered, then the safe state, exit 0"
