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
set -u
. tests/can/hil_common.sh
hil_run lostnode; rc=$?
(( rc == 77 )) && exit 77
(( rc == 0 )) || { echo "FAIL: scenario exit $rc"; cat "$dir/ctl.out" "$dir/emu.out"; exit 1; }
failed=0
grep "ticks\|hal socketcan" "$dir/ctl.out"
cycles=$(hal_val cycles)
expect "2000 ticks; every cycle but the stalls' timeouts ticked ($cycles cycles)" \
  '(( $(ticks) == 2000 && cycles >= 2000 && cycles <= 2000 + 20 ))'
expect "joint 4 lost, nothing else" '(( $(hal_val lost_mask) == 0x010 ))'
expect "robot in the safe state" '(( $(hal_val safe_latched) == 1 ))'
expect "said on stderr" 'grep -q "event 5: node 5 (rf_hfe on vcan1) lost: no state for 3 cycles" "$dir/ctl.out"'
expect "said on LCM (the fault, and the backend's safe state once)" \
  '(( $(probe_events 5 "node 5 (rf_hfe on vcan1) lost") == 1 && $(probe_events 7 "safe state: node 5 (rf_hfe on vcan1) lost") == 1 ))'
expect "missed cycles: the 3 before the verdict (+ stalls, at most 1 % of the cycles)" \
  '(( $(hal_val missed_cycles) >= 3 && $(hal_val missed_cycles) <= 3 + cycles / 100 ))'
echo "note: max latency $(hal_val latency_max_us) us"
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
expect "no torque command after the NMT" \
  '! awk "/ NMT cmd=0x80 /{p=1} p && / CMD / && !/ mode=0 /{bad=1} END{exit !bad}" "$dir/canmon.dump"'
expect "boards left operational (preop: the 12 and the IMU's)" \
  '(( $(grep -o "node states.*" "$dir/emu.out" | grep -o preop | wc -l) == 13 ))'
exit "$failed"
