#!/usr/bin/env bash
# HIL on vcan: one board (joint 4, rf_hfe on vcan1) goes silent at cycle 1000 under hyqctl
# (standing, --cycles 2000). The backend must declare it lost after 3 cycles, put the robot in
# its safe state (NMT enter-preop to all, SAFE commands from then on), say so on stderr and on
# LCM (KIND_FAULT, KIND_SAFE_STATE), and keep cycling with the other 11 nodes without waiting
# for the lost one.
# Host stalls: the machine is shared and pauses the guest for 100+ ms at times; a stall longer
# than the HAL's timeout (wait_us 200 ms) is a timeout and a missed cycle that is not the
# backend's fault. So "the other 11 answered" is judged per node from the bus log (each
# answered its SYNC in >= 99 % of the cycles after the verdict) rather than as zero timeouts,
# and stalls may add up to 1 % of the cycles to the 3 missed before the verdict. A backend
# that waited for, or kept counting, the lost node, or lost the others, still fails both.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/hil_lib.sh"
hil_guest() {
  start_candump
  start_emu --wd-ms 5000 --gather-ms 1000 --mute 4@1000
  start_probe 600
  sleep 0.3 # both sockets bound before the first NMT
  "${hyqctl[@]}" --hal "$(hil_url 200000)" --cycles 2000 >"$outdir/ctl.out" 2>&1
  echo "hil: hyqctl_exit=$?"
  stop_probe
  finish
}
hil_scenario lostnode "$@"
hil_run; rc=$?
(( rc == 77 )) && exit 77 # uml-run said SKIP: why
(( rc == 0 )) || { cat "$dir/ctl.out" "$dir/emu.out"; fail "scenario exit $rc"; }
failed=0
grep "^hyqctl: result" "$dir/ctl.out"
cycles=$(sc_val cycles)
expect "2000 ticks, exit 0; every cycle but the stalls' timeouts ticked ($cycles cycles)" \
  '(( $(ctl_result "$dir/ctl.out" ticks) == 2000 && cycles >= 2000 && cycles <= 2000 + 20 )) && [[ $(guest_val hyqctl_exit) == 0 ]]'
expect "joint 4 lost, nothing else" '(( $(sc_val lost_mask) == 0x010 ))'
expect "robot in the safe state" '(( $(sc_val safe_latched) == 1 ))'
expect "said on stderr" 'grep -q "event 5: node 5 (rf_hfe on vcan1) lost: no state for 3 cycles" "$dir/ctl.out"'
expect "said on LCM (the fault, and the backend's safe state once)" \
  '(( $(probe_events 5 "node 5 (rf_hfe on vcan1) lost") == 1 && $(probe_events 7 "safe state: node 5 (rf_hfe on vcan1) lost") == 1 ))'
expect "missed cycles: the 3 before the verdict (+ stalls, at most 1 % of the cycles)" \
  '(( $(sc_val missed_cycles) >= 3 && $(sc_val missed_cycles) <= 3 + cycles / 100 ))'
echo "note: max latency $(sc_val latency_max_us) us"
"$BIN/hyq-canmon" --dump -p 0 -I "$dir/bus.log" >"$dir/canmon.dump"
# From the bus log: after the verdict (the first enter-preop NMT), the SYNCs on each bus and, per
# node, the state frames answering the SYNC of their bus before the next one went out.
read -r after min_answered < <(awk '
  / NMT cmd=0x80 / && !v { v = 1 }
  / SYNC / { c[$2] = $4; if (v && $2 == "vcan0") n++ }
  v && / STATE / { split($4, a, "="); node = a[2]
                   for (i = 5; i <= NF; i++) if ($i ~ /^seq=/) seq = substr($i, 5)
                   if ("counter=" seq == c[$2]) ok[node]++ }
  END { m = -1; for (j = 1; j <= 12; j++) if (j != 5 && (m < 0 || ok[j] < m)) m = ok[j] + 0
        print n + 0, m }' "$dir/canmon.dump")
expect "the other 11 nodes each answered >= 99 % of the $after cycles after the loss" \
  '(( after >= 990 && 100 * min_answered >= 99 * after ))'
# After the enter-preop NMT, every command on the bus must be SAFE.
expect "NMT enter-preop to all on every bus (the 4 joint buses and the IMU's)" \
  '(( $(grep -c " NMT cmd=0x80 node=0" "$dir/canmon.dump") >= 5 ))'
expect "no torque command after the NMT" 'no_torque_after_nmt "$dir/canmon.dump"'
expect "boards left operational (preop: the 12 and the IMU's)" \
  '[[ $(emu_states) == "preop preop preop preop preop preop preop preop preop preop preop preop" && $(emu_imu_state) == preop ]]'
exit "$failed"
