#!/usr/bin/env bash
# HIL on vcan: error-passive on a joint bus under hyqctl (standing; docs/can-bus.md section 6: a FAULT event at once,
# the safe state if the bus is still passive 100 cycles later, URL option passive=). The error
# frame a CAN controller's driver sends on the transition (CAN_ERR_CRTL, TX_PASSIVE) is
# injected on vcan1 mid-run:
#   stay     nothing follows: the safe state, 99-100 SYNCs after the error frame in the log (the
#            cycle it arrived in is the first of the 100), naming the bus
#   recover  error-active (CAN_ERR_CRTL_ACTIVE) follows 50 ms later: an INFO event, no safe
#            state (run with passive=1000: starting cansend twice takes 30-200 ms of a guest
#            that cycles at 1-8 ms)
set -u
. tests/can/hil_common.sh
hil_run passive; rc=$?
(( rc == 77 )) && exit 77
(( rc == 0 )) || { echo "FAIL: scenario exit $rc"; exit 1; }
failed=0
val() { hal_val "$2" "$dir/$1/ctl.out"; }
for sub in stay recover; do
  "$BIN/hyq-canmon" --dump -p 0 -I "$dir/$sub/bus.log" >"$dir/$sub/canmon.dump"
  # SYNCs on vcan1 from the error frame to the enter-preop NMT, and the time between
  read -r n_sync dt_ms < <(awk '$2 == "vcan1"' "$dir/$sub/canmon.dump" | awk '
    / ERROR class=0x004/ && !e { e = 1; t = $1 }
    e && / SYNC / { n++ }
    e && / NMT cmd=0x80 / { printf "%d %.1f\n", n, ($1 - t) * 1e3; found = 1; exit }
    END { if (!found) print n + 0, -1 }')
  echo "== $sub: $n_sync SYNCs after the error frame, enter-preop at $dt_ms ms (-1: none)"
  expect "$sub: the error frame was injected and recorded" \
    'grep -q "passive $sub: cansend passive exit 0" "$dir/guest.out" && grep -q " ERROR class=0x004" "$dir/$sub/canmon.dump"'
  expect "$sub: said at once (a FAULT event naming the bus)" \
    'grep -q "event 5: bus vcan1: passive" "$dir/$sub/ctl.out"'
  expect "$sub: all its cycles ran, nothing lost" '(( $(val $sub missed_cycles) == 0 && $(val $sub lost_mask) == 0 ))'
done
expect "stay: the safe state after 100 cycles of error-passive, naming the bus" \
  '(( $(val stay safe_latched) == 1 )) && [[ $(hal_safe_events "$dir/stay/ctl.out" | head -n1) == *"safe state: bus vcan1: error-passive for 100 cycles"* ]]'
read -r n_sync _ < <(awk '$2 == "vcan1"' "$dir/stay/canmon.dump" | awk '/ ERROR class=0x004/ && !e {e = 1} e && / SYNC / {n++} e && / NMT cmd=0x80 / {print n; exit}')
expect "stay: 99-100 SYNCs from the error frame to the safe state (got ${n_sync:-none})" \
  '(( ${n_sync:-0} >= 99 && ${n_sync:-0} <= 100 ))'
expect "stay: the HAL counted the passive cycles" '(( $(val stay passive_cycles) >= 100 ))'
expect "stay: no torque command after the NMT" \
  '! awk "/ NMT cmd=0x80 /{p=1} p && / CMD / && !/ mode=0 /{bad=1} END{exit !bad}" "$dir/stay/canmon.dump"'
expect "recover: back to error-active said (INFO, on LCM), no safe state" \
  '(( $(probe_events 9 "bus vcan1: active" "$dir/recover/probe.out") == 1 && $(val recover safe_latched) == 0 ))'
expect "recover: passive for some cycles, fewer than its 1000 ($(val recover passive_cycles))" \
  '(( $(val recover passive_cycles) >= 1 && $(val recover passive_cycles) < 1000 ))'
expect "recover: no enter-preop NMT before the HAL closed (one per bus at close, IMU's too)" \
  '(( $(grep -c " NMT cmd=0x80 " "$dir/recover/canmon.dump") == 5 ))'
exit "$failed"
