#!/usr/bin/env bash
# SIGTERM (and SIGINT) end hyqctl in the safe state: exit 0, a KIND_SAFE_STATE event naming the
# signal, and the last joint commands on HYQ_CMD are all MODE_SAFE, after torque (or PD) commands before.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/lcm_loop.sh"
need hyqctl hyq-lcm-probe
for sig in TERM INT; do
  url=$(pick_url)
need_udpm "$url"
  start_loop --autostart --config "$conf"
  sleep 0.3
  stop "$sig" "$ctl"
  [[ $rc == 0 ]] || fail "hyqctl exit status $rc after SIG$sig"
  sleep 0.1 # the last messages reach the probe
  stop TERM "$probe"
  s=$tmp/probe.log
  grep -q "^event kind=7 .*SIG$sig: safe state" "$s" || fail "no SAFE_STATE event for SIG$sig"
  [[ $(kv "$s" active_seen cmd) == 1 ]] || fail "no torque or PD command before SIG$sig"
  [[ $(kv "$s" last_all_safe cmd) == 1 ]] || fail "last command not MODE_SAFE after SIG$sig"
  [[ $(kv "$s" last_state_seq cmd) -gt 0 ]] || fail "last command answers no state"
  # One LCM for the sim backend and the status: no echo, every state on it is the robot's own.
  # (The probe may stop before the last state it fed comes back to it: <=, not ==.)
  [[ $(kv "$s" n state) -le $(kv "$s" fed state) ]] || fail "HYQ_STATE echoed (doubled)"
  echo "ok: SIG$sig -> exit 0, SAFE_STATE event, last of $(kv "$s" n cmd) commands MODE_SAFE"
  pids=()
done
