#!/usr/bin/env bash
# HIL on vcan: transmit errors. 2 s into a run of hyqctl (standing) its transmit queue on vcan1
# fills as a saturated bus fills it (tc: its frames, classified by CAN id, leave at 62 a second,
# 4 may wait, the rest is refused with ENOBUFS; the boards' frames pass). The backend must retry
# each refused frame once, count what it could not send (hal stats tx_errors, tx_dropped,
# tx_missed_cycles), not wait for the answers to a SYNC that did not go out, and after 3 cycles
# with unsent frames on the bus within 100 (txfail=3; the queue trickles, so they need not be in
# a row) latch the safe state naming the bus and the error, before the lost-node rule would;
# SAFE commands everywhere from then on.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/hil_lib.sh"
hil_guest() {
  start_candump
  # vcan1's queue fills: the emulator's cycle then waits 50 ms for a SYNC that does not come
  start_emu --wd-ms 5000 --gather-ms 50
  sleep 0.3 # both sockets bound before the first NMT
  "${hyqctl[@]}" --hal "$(hil_url 2000000)" --duration 4 >"$outdir/ctl.out" 2>&1 &
  local ctl_pid=$! m moddir
  sleep 2
  # The controller's transmit queue on vcan1 as a saturated bus leaves it: its frames (NMT
  # 0x000, SYNC 0x080, CMD 0x200-0x27f, classified by CAN id) leave at 62 a second (8 kbit/s
  # of 16-byte frames), 4 may wait, the rest is refused with ENOBUFS. The boards' frames
  # share the vcan but not that queue (on a real bus each node has its own controller).
  read -r _ _ moddir _ <build/uml/.choice 2>/dev/null || moddir=/nonexistent
  for m in sch_tbf sch_prio cls_basic em_canid; do
    [[ -d /sys/module/$m ]] || busybox insmod "$moddir/net/sched/$m.ko" || echo "hil: insmod $m failed"
  done
  tc qdisc add dev vcan1 root handle 1: prio bands 2 priomap 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 &&
    tc qdisc add dev vcan1 parent 1:2 handle 20: tbf rate 8kbit burst 64 limit 64 &&
    tc filter add dev vcan1 parent 1: basic \
      match 'canid(sff 0x000:0x7ff sff 0x080:0x7ff sff 0x200:0x780)' flowid 1:2
  echo "hil: tc_throttle_exit=$?"
  echo "hil: tc: controller's queue on vcan1 throttled at $EPOCHREALTIME"
  wait "$ctl_pid"; echo "hil: hyqctl_exit=$?"
  tc -s qdisc show dev vcan1 | sed 's/^/hil: /'
  tc qdisc del dev vcan1 root
  finish
}
hil_scenario txerr "$@"
hil_run; rc=$?
(( rc == 77 )) && exit 77 # uml-run said SKIP: why
(( rc == 0 )) || { cat "$dir/ctl.out" "$dir/emu.out"; fail "scenario exit $rc"; }
failed=0
grep "event\|^hyqctl: result" "$dir/ctl.out"
expect "the queue was throttled" '[[ $(guest_val tc_throttle_exit) == 0 ]]'
expect "hyqctl ran to its --duration, exit 0" \
  '[[ $(guest_val hyqctl_exit) == 0 && $(ctl_result "$dir/ctl.out" stop) == duration ]]'
expect "send errors counted (tx_errors, tx_dropped, tx_missed_cycles)" \
  '(( $(sc_val tx_errors) > 0 && $(sc_val tx_dropped) > 0 && $(sc_val tx_missed_cycles) > 0 ))'
echo "note: $(sc_val tx_errors) failed writes, $(sc_val tx_retry_ok) frames out on the retry, $(sc_val tx_dropped) dropped, $(sc_val tx_missed_cycles) cycles with unsent frames"
expect "the backend's safe state for the transmit fault, first (before the lost nodes)" \
  '[[ $(hal_safe_events | head -n1) == *"safe state: bus vcan1: frames not sent in 3 of "*" cycles (No buffer space available)"* ]] && (( $(sc_val safe_latched) == 1 ))'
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
expect "no torque command after the NMT, on any bus" 'no_torque_after_nmt "$dir/canmon.dump"'
exit "$failed"
