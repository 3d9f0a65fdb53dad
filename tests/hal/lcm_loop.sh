# The LCM loop of the closed-loop checks (sourced after tests/lib/check.sh): hyqctl on the sim
# backend against the fake lockstep robot (hyq-lcm-probe --feed) on a multicast port of this
# run only.

# hyqctl config for the checks that are not about a lost stream: this machine (2 vCPU VM) pauses
# SCHED_OTHER processes for 100 ms now and then under load (CFS bandwidth throttling, measured),
# while a SCHED_FIFO hyqctl runs on; with the default 50 ms the fake robot or hyq-sim pausing
# would rightly count as a lost stream and end the trot. Also exercises --config.
conf=$tmp/hyqctl-test.conf
printf '# integration checks: survive 100 ms pauses of the state source\nsafety.stale_timeout_s = 0.5\n' >"$conf"

# A multicast URL of this run only: ttl=0 keeps it on the host, the port keeps other runs (and
# anyone on the default port 7667) out of it.
pick_url() {
  local port=$(( 20000 + (RANDOM * 32768 + RANDOM + $$) % 40000 ))
  echo "udpm://239.255.76.67:$port?ttl=0"
}

# need_udpm URL: skip if this machine cannot open LCM multicast (a network namespace without a
# multicast route: `ip route add 224.0.0.0/4 dev lo` fixes it).
need_udpm() {
  $RUN "$HELPERS/hyq-lcm-probe" --lcm "$1" --duration 0.01 >"$tmp/udpm.log" 2>&1 ||
    skip "LCM cannot open $1 here (no multicast route?): $(head -n 1 "$tmp/udpm.log")"
}

# Starts the probe (fake lockstep robot with --feed) and hyqctl on $url; waits until the
# controller's start event is on LCM (in $EVENT_LOG if set, else the probe's log). Sets probe
# and ctl pids. Extra hyqctl args: "$@".
start_loop() {
  $RUN "$HELPERS/hyq-lcm-probe" --lcm "$url" --feed --duration 60 ${PROBE_ARGS:-} \
    >"$tmp/probe.log" 2>&1 &
  probe=$!; pids+=("$probe")
  wait_grep "$tmp/probe.log" "^listening" 10 || fail "hyq-lcm-probe did not start"
  $RUN "$BIN/hyqctl" --hal "sim://$url" "$@" >"$tmp/hyqctl.log" 2>&1 &
  ctl=$!; pids+=("$ctl")
  wait_grep "${EVENT_LOG:-$tmp/probe.log}" "^event kind=8 " 10 ||
    fail "no GAIT_CHANGED event from hyqctl --autostart"
}

# ctl_val KEY [LOG]: a counter of hyqctl's "hyqctl: result KEY=VALUE ..." line at exit (its
# --help), in LOG (default $tmp/hyqctl.log); the HAL's typed counters as hal.NAME
# (hal.states_read, hal.malformed, ...), the sim backend's own as hal.sim.NAME
ctl_val() { kv "${2:-$tmp/hyqctl.log}" "$1" "hyqctl: result"; }
