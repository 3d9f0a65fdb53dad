#!/usr/bin/env bash
# HIL on vcan: one board (joint 4, rf_hfe on vcan1) goes silent at cycle 1000. The backend
# must declare it lost after 3 cycles, put the robot in its safe state (NMT enter-preop to
# all, SAFE commands from then on), say so on stderr and on LCM (KIND_FAULT, KIND_SAFE_STATE),
# and keep cycling with the other 11 nodes without waiting for the lost one.
# Host stalls: the machine is shared and pauses the guest for 100+ ms at times; a stall longer
# than the HAL's timeout (200 ms) is a timeout and a missed cycle that is not the backend's
# fault. So "the other 11 answered" is judged per node (each answered in time in >= 99 % of
# the cycles after the verdict) rather than as zero timeouts, and stalls may add up to 1 % of
# the cycles to the 3 missed before the verdict. A backend that waited for, or kept counting,
# the lost node, or lost the others, still fails both.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/hil_lib.sh"
hil_guest() {
  start_candump
  start_emu --wd-ms 5000 --gather-ms 1000 --mute 4@1000
  sleep 0.3 # both sockets bound before the first NMT
  "$HELPERS/hyq-canhal" --cycles 2000 --timeout-us 200000 "$url" >"$outdir/hal.out" 2>&1
  echo "hil: hyq_canhal_exit=$?"
  finish
}
hil_scenario lostnode "$@"
hil_run; rc=$?
(( rc == 77 )) && exit 77 # uml-run said SKIP: why
(( rc == 0 )) || { cat "$dir/hal.out" "$dir/emu.out"; fail "scenario exit $rc"; }
failed=0
tail -n1 "$dir/hal.out"
expect "all 2000 cycles ran" '(( $(hal_val cycles) == 2000 ))'
expect "joint 4 lost, nothing else" '[[ $(hal_val lost_mask) == 0x010 ]]'
expect "robot in the safe state" '(( $(hal_val safe) == 1 ))'
expect "said on stderr" 'grep -q "node 5 (rf_hfe on vcan1) lost: no state for 3 cycles" "$dir/hal.out"'
expect "said on LCM (fault + safe-state events)" \
  '(( $(hal_val lcm_events) >= 2 && $(hal_val lcm_safe_events) == 1 ))'
expect "missed cycles: the 3 before the verdict (+ stalls, at most 1 % of the cycles)" \
  '(( $(hal_val missed) >= 3 && $(hal_val missed) <= 3 + $(hal_val cycles) / 100 ))'
echo "note: $(hal_val timeouts) timeouts (stalls over 200 ms), max latency $(hal_val lat_max_us) us"
expect "the other 11 nodes each answered >= 99 % of the $(hal_val after_loss_cycles) cycles after the loss" \
  '(( $(hal_val after_loss_cycles) >= 990 && 100 * $(hal_val after_loss_min_answered) >= 99 * $(hal_val after_loss_cycles) ))'
"$BIN/hyq-canmon" --dump -p 0 -I "$dir/bus.log" >"$dir/canmon.dump"
# After the enter-preop NMT, every command on the bus must be SAFE.
expect "NMT enter-preop to all on every bus" \
  '(( $(grep -c " NMT cmd=0x80 node=0" "$dir/canmon.dump") >= 4 ))'
expect "no torque command after the NMT" 'no_torque_after_nmt "$dir/canmon.dump"'
expect "boards left operational (preop)" \
  '[[ $(emu_states) == "preop preop preop preop preop preop preop preop preop preop preop preop" ]]'
exit "$failed"
