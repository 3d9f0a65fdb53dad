#!/usr/bin/env bash
# HIL on vcan: a bus-off error frame (CAN_ERR_BUSOFF, what a CAN controller's driver reports)
# arrives on vcan1 mid-run under hyqctl (standing). The backend must see it through its error
# filter, latch the safe state naming the bus, say so on stderr and LCM, and command SAFE from
# then on.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/hil_lib.sh"
hil_guest() {
  start_candump
  start_emu --wd-ms 5000 --gather-ms 1000
  start_probe 30
  sleep 0.3 # both sockets bound before the first NMT
  # 2 s before the error frame, 2 s after (1500 cycles took 1.8 s here: done before it)
  "${hyqctl[@]}" --hal "$(hil_url 2000000)" --duration 4 >"$outdir/ctl.out" 2>&1 &
  local ctl_pid=$!
  sleep 2
  # what a controller's driver reports on bus-off (CAN_ERR_FLAG | CAN_ERR_BUSOFF), injected
  cansend vcan1 20000040#0000000000000000; echo "hil: cansend_busoff_exit=$?"
  wait "$ctl_pid"; echo "hil: hyqctl_exit=$?"
  stop_probe
  finish
}
hil_scenario busoff "$@"
hil_run; rc=$?
(( rc == 77 )) && exit 77 # uml-run said SKIP: why
(( rc == 0 )) || { cat "$dir/ctl.out" "$dir/emu.out"; fail "scenario exit $rc"; }
failed=0
grep "event\|^hyqctl: result" "$dir/ctl.out"
expect "the error frame was injected" '[[ $(guest_val cansend_busoff_exit) == 0 ]]'
expect "hyqctl ran to its --duration, exit 0" \
  '[[ $(guest_val hyqctl_exit) == 0 && $(ctl_result "$dir/ctl.out" stop) == duration ]]'
expect "bus-off seen and said" 'grep -q "event 5: bus vcan1: bus-off" "$dir/ctl.out"'
expect "robot in the safe state for it, no node lost" \
  '(( $(sc_val safe_latched) == 1 && $(sc_val lost_mask) == 0 )) && [[ $(hal_safe_events | head -n1) == *"safe state: bus vcan1: bus-off"* ]]'
expect "said on LCM, once" '(( $(probe_events 7 "safe state: bus vcan1: bus-off") == 1 ))'
"$BIN/hyq-canmon" --dump -p 0 -I "$dir/bus.log" >"$dir/canmon.dump"
expect "the error frame is in the log" 'grep -q " ERROR class=0x040" "$dir/canmon.dump"'
expect "no torque command after the NMT" 'no_torque_after_nmt "$dir/canmon.dump"'
exit "$failed"
