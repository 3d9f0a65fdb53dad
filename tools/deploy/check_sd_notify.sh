#!/usr/bin/env bash
# hyqctl under systemd's notify protocol (the unit's Type=notify, WatchdogSec=), without a
# systemd: a Python datagram socket stands in for $NOTIFY_SOCKET and records what arrives.
#   - READY=1 once the loop runs, WATCHDOG=1 every quarter of WATCHDOG_USEC (200 ms here),
#     STOPPING=1 at the end;
#   - hyqctl stopped (SIGSTOP) for 0.6 s, a hung loop: no ping in that time, so systemd would
#     kill it (and the boards' command watchdog take the valves safe);
#   - WATCHDOG_PID naming another process: no pings; a malformed WATCHDOG_USEC: refused by name.
. "$(dirname "$0")/../../tests/lib/check.sh"
need hyqctl
sock=$tmp/notify.sock
/usr/bin/python3 - "$sock" "$tmp/notify.log" <<'PY' &
import socket, sys, time
s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
s.bind(sys.argv[1])
s.settimeout(8.0)
with open(sys.argv[2], "w", buffering=1) as log:
    log.write("listening\n")
    try:
        while True:
            msg = s.recv(4096).decode()
            log.write("%.3f %s\n" % (time.monotonic(), msg))
    except socket.timeout:
        pass
PY
listener=$!; pids+=("$listener")
wait_grep "$tmp/notify.log" "^listening" 5 || fail "the notify listener did not start"
NOTIFY_SOCKET=$sock WATCHDOG_USEC=200000 $RUN "$BIN/hyqctl" --hal sim://memq:// --no-rt --duration 2 \
  >"$tmp/ctl.log" 2>&1 &
ctl=$!
sleep 0.7; kill -STOP "$ctl"; sleep 0.6; kill -CONT "$ctl"
wait "$ctl"; rc=$?
[[ $rc == 0 ]] || fail "hyqctl exit $rc: $(tail -n 3 "$tmp/ctl.log")"
grep -q "systemd: READY, watchdog fed from the loop" "$tmp/ctl.log" || fail "hyqctl did not say it feeds the watchdog: $(grep systemd "$tmp/ctl.log")"
# the same twice more: another process's watchdog, a malformed one
NOTIFY_SOCKET=$sock WATCHDOG_USEC=200000 WATCHDOG_PID=1 $RUN "$BIN/hyqctl" --hal sim://memq:// --no-rt \
  --duration 0.5 >"$tmp/ctl2.log" 2>&1 || fail "hyqctl (WATCHDOG_PID=1) failed"
NOTIFY_SOCKET=$sock WATCHDOG_USEC=2x $RUN "$BIN/hyqctl" --hal sim://memq:// --no-rt --duration 0.5 \
  >"$tmp/ctl3.log" 2>&1; rc3=$?
stop TERM "$listener"
/usr/bin/python3 - "$tmp/notify.log" <<'PY' || fail "the notifications: $(head -c 600 "$tmp/notify.log")"
import sys
rows = [l.split(" ", 1) for l in open(sys.argv[1]) if l[0].isdigit()]
msgs = [(float(t), m.strip()) for t, m in rows]
# the first run: READY, pings, STOPPING; then the second: READY, STOPPING, no ping
i = [k for k, (_, m) in enumerate(msgs) if m == "STOPPING=1"]
assert len(i) == 2, msgs
first, second = msgs[:i[0] + 1], msgs[i[0] + 1:i[1] + 1]
assert first[0][1] == "READY=1" and second[0][1] == "READY=1", (first[:1], second[:1])
pings = [t for t, m in first if m == "WATCHDOG=1"]
gaps = [b - a for a, b in zip(pings, pings[1:])]
long = [g for g in gaps if g > 0.3]
print("pings %d, gaps median %.3f s, longest %.3f s; the second run: %d pings" % (
    len(pings), sorted(gaps)[len(gaps) // 2], max(gaps), sum(m == "WATCHDOG=1" for _, m in second)))
assert 20 <= len(pings) <= 40, len(pings)            # 2 s at one per 50 ms, less the stop
assert 0.04 <= sorted(gaps)[len(gaps) // 2] <= 0.07, gaps
assert len(long) == 1 and long[0] >= 0.55, long       # the stop: no ping while hung
assert not any(m == "WATCHDOG=1" for _, m in second)  # WATCHDOG_PID=1: not ours
PY
[[ $rc3 == 2 ]] && grep -q "WATCHDOG_USEC='2x': malformed" "$tmp/ctl3.log" ||
  fail "a malformed WATCHDOG_USEC: exit $rc3, $(cat "$tmp/ctl3.log")"
ok "READY, WATCHDOG=1 every 50 ms from the loop (none while it hung), STOPPING; another process's watchdog ignored; a malformed one refused"
