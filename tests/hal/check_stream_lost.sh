#!/usr/bin/env bash
# A lost state stream: the fake robot stops after 1 s; hyqctl says so (KIND_FAULT "state stream
# lost"), ctl enters its safe state, and MODE_SAFE commands keep coming every period while the
# controller runs on.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/lcm_loop.sh"
need hyqctl hyq-lcm-probe
url=$(pick_url)
need_udpm "$url"
PROBE_ARGS="--feed-for 1" start_loop --autostart
wait_grep "$tmp/probe.log" "^feed stopped" 10 || fail "the probe did not stop feeding"
wait_grep "$tmp/probe.log" "^event kind=5 .*state stream lost" 5 || fail "no stream-lost event"
wait_grep "$tmp/probe.log" "^event kind=7 .*\(stale\|timeout\)" 5 || fail "no safe-state event"
sleep 0.5
kill -0 "$ctl" 2>/dev/null || fail "hyqctl exited on a lost stream"
stop TERM "$probe"
s=$tmp/probe.log
[[ $(kv "$s" last_all_safe cmd) == 1 ]] || fail "commands not MODE_SAFE while the stream is lost"
[[ $(kv "$s" ctl_state status) == 2 ]] || fail "ctl not in STATE_SAFE"
stop TERM "$ctl"
[[ $rc == 0 ]] || fail "hyqctl exit status $rc"
(( $(ctl_val stale_ticks) > 0 && $(ctl_val lost_episodes) >= 1 )) ||
  fail "hyqctl did not count the stale ticks and the lost stream: $(grep '^hyqctl: result ' "$tmp/hyqctl.log")"
ok "stream lost -> FAULT event, STATE_SAFE, MODE_SAFE commands; $(ctl_val ticks) ticks ($(ctl_val stale_ticks) stale)"
