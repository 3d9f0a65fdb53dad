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
# one timeout (safety.stale_timeout_s, 50 ms; issue 27: a --lost-after of 0.3 s came first)
ms=$(sed -n 's/^hyqctl: event 5: state stream lost: no state for \([0-9.]*\) ms.*/\1/p' "$tmp/hyqctl.log" | head -n 1)
awk -v m="$ms" 'BEGIN {exit !(m != "" && m >= 50 && m < 250)}' ||
  fail "the stream lost after '$ms' ms without a state (expected safety.stale_timeout_s, 50 ms)"
# the tick's latency (a state's arrival to its command): counted, p99 <= max
p99=$(ctl_val latency_p99_us) max=$(ctl_val latency_max_us)
(( p99 > 0 && p99 <= max )) || fail "latency p99 '$p99' us, max '$max' us"
[[ $(kv "$s" latency_max_us status) -gt 0 ]] || fail "the status carries no latency: $(grep -m1 '^status' "$s")"
ok "stream lost after $ms ms -> FAULT event, STATE_SAFE, MODE_SAFE commands; $(ctl_val ticks) ticks ($(ctl_val stale_ticks) stale); latency p99 $p99 us, max $max us"
