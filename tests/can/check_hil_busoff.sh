#!/usr/bin/env bash
# HIL on vcan: a bus-off error frame (CAN_ERR_BUSOFF, what a CAN controller's driver reports)
# arrives on vcan1 mid-run under hyqctl (standing). The backend must see it through its error
# filter, latch the safe state naming the bus, say so on stderr and LCM, and command SAFE from
# then on.
set -u
. tests/can/hil_common.sh
hil_run busoff; rc=$?
(( rc == 77 )) && exit 77
(( rc == 0 )) || { echo "FAIL: scenario exit $rc"; cat "$dir/ctl.out" "$dir/emu.out"; exit 1; }
failed=0
grep "event\|hal socketcan" "$dir/ctl.out"
expect "the error frame was injected" 'grep -q "cansend bus-off exit 0" "$dir/guest.out"'
expect "bus-off seen and said" 'grep -q "event 5: bus vcan1: bus-off" "$dir/ctl.out"'
expect "robot in the safe state for it, no node lost" \
  '(( $(hal_val safe_latched) == 1 && $(hal_val lost_mask) == 0 )) && [[ $(hal_safe_events | head -n1) == *"safe state: bus vcan1: bus-off"* ]]'
expect "said on LCM, once" '(( $(probe_events 7 "safe state: bus vcan1: bus-off") == 1 ))'
"$BIN/hyq-canmon" --dump -p 0 -I "$dir/bus.log" >"$dir/canmon.dump"
expect "the error frame is in the log" 'grep -q " ERROR class=0x040" "$dir/canmon.dump"'
expect "no torque command after the NMT" \
  '! awk "/ NMT cmd=0x80 /{p=1} p && / CMD / && !/ mode=0 /{bad=1} END{exit !bad}" "$dir/canmon.dump"'
exit "$failed"
