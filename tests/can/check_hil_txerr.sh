#!/usr/bin/env bash
# HIL on vcan: transmit errors. 2 s into a run of hyqctl (standing) its transmit queue on vcan1
# fills as a saturated bus fills it (tc: its frames, classified by CAN id, leave at 62 a second,
# 4 may wait, the rest is refused with ENOBUFS; the boards' frames pass). The backend must retry each
# refused frame once, count what it could not send (hal stats tx_errors, tx_dropped,
# tx_missed_cycles), not wait for the answers to a SYNC that did not go out, and after 3 cycles
# with unsent frames on the bus within 100 (txfail=3; the queue trickles, so they need not be in
# a row) latch the safe state naming the bus and the error, before the lost-node rule would;
# SAFE commands everywhere from then on.
set -u
. tests/can/hil_common.sh
hil_run txerr; rc=$?
(( rc == 77 )) && exit 77
(( rc == 0 )) || { echo "FAIL: scenario exit $rc"; cat "$dir/ctl.out" "$dir/emu.out"; exit 1; }
failed=0
grep "event\|hal socketcan" "$dir/ctl.out"
expect "the queue was throttled" 'grep -q "queue on vcan1 throttled, exit 0" "$dir/guest.out"'
expect "send errors counted (tx_errors, tx_dropped, tx_missed_cycles)" \
  '(( $(hal_val tx_errors) > 0 && $(hal_val tx_dropped) > 0 && $(hal_val tx_missed_cycles) > 0 ))'
echo "note: $(hal_val tx_errors) failed writes, $(hal_val tx_retry_ok) frames out on the retry, $(hal_val tx_dropped) dropped, $(hal_val tx_missed_cycles) cycles with unsent frames"
expect "the backend's safe state for the transmit fault, first (before the lost nodes)" \
  '[[ $(hal_safe_events | head -n1) == *"safe state: bus vcan1: frames not sent in 3 of "*" cycles (No buffer space available)"* ]] && (( $(hal_val safe_latched) == 1 ))'
expect "said once" '(( $(grep -c "event 5: bus vcan1: frames not sent" "$dir/ctl.out") == 1 ))'
"$BIN/hyq-canmon" --dump -p 0 -I "$dir/bus.log" >"$dir/canmon.dump"
# From the first SYNC that did not reach vcan1 (a vcan0 SYNC without a vcan1 twin within 0.5 s;
# refused ones never reach the bus, queued ones arrive late) to the safe state's NMT on vcan0.
read -r n_sync n_unsent dt_ms < <(python3 - "$dir/canmon.dump" <<'PY'
import sys
s0, s1, nmt = [], [], None
for line in open(sys.argv[1]):
    f = line.split()
    if len(f) < 4:
        continue
    if f[2] == "SYNC":
        (s0 if f[1] == "vcan0" else s1 if f[1] == "vcan1" else []).append((float(f[0]), f[3]))
    elif f[2] == "NMT" and f[1] == "vcan0" and f[3] == "cmd=0x80" and nmt is None and s0:
        nmt = float(f[0])
unsent = [t for t, c in s0 if not any(c == c1 and t <= t1 <= t + 0.5 for t1, c1 in s1)]
if not unsent or nmt is None:
    print(-1, -1, -1)
else:
    first = unsent[0]
    print(sum(1 for t, _ in s0 if first <= t <= nmt), sum(1 for t in unsent if t <= nmt),
          f"{(nmt - first) * 1e3:.1f}")
PY
)
echo "note: $n_sync cycles ($n_unsent of their SYNCs unsent on vcan1) and $dt_ms ms from the first SYNC that did not reach vcan1 to the safe state"
expect "safe by the 3rd unsent SYNC at the latest (a cycle may fail by its commands alone), within 100 cycles" \
  '(( n_unsent >= 1 && n_unsent <= 3 && n_sync <= 100 ))'
expect "no torque command after the NMT, on any bus" \
  '! awk "/ NMT cmd=0x80 /{p=1} p && / CMD / && !/ mode=0 /{bad=1} END{exit !bad}" "$dir/canmon.dump"'
exit "$failed"
