#!/usr/bin/env bash
# The final HIL test: hyqctl trots onto the 11 cm platform with the robot on the joint bus.
# In UML (or on a kernel with vcan): hyq-sim --bus poses as the 12 valve boards and the IMU on
# vcan0..4 (lockstep on SYNC), hyqctl runs on the SocketCAN HAL backend, hyq-sim grades;
# all five buses are recorded in candump -L format and the log is decoded with the DBC
# (cantools) and the C codec, which must agree on every frame. Passes on the controller's
# success (all four feet on the platform); for comparison the same run over LCM (hyqctl +
# hyq-sim on this host) and the in-process trial (hyq-trial) are printed, to tell a
# controller failure from a bus one (the outcomes need not agree: see docs/can-bus.md).
# Wall time (CI: about 2 min at most): in UML a cycle costs about 5 ms of wall time here with
# the recorder hyq-canrec (candump -L format, batched reads), 7-11 ms with candump itself
# (TROT_CANDUMP=1), which reads once per frame. The platform face is at TROT_DISTANCE (0.55 m:
# at 0.45 m the front feet start against it; closer than the trials' 0.65 m, so that the hind
# feet get there in time) and the run is TROT_DURATION_S (28) simulated seconds: success includes
# the walk-on, 10 s and 1 m in the operator's trot once it is back after the fourth foot up
# (hyq-trial, seed 1: up at 14.1 s, the trot back at 16.9 s, the walk-on done at 26.9 s; 24 s
# fails); truth is published every 100 periods (nothing here reads it). TROT_SEED (1). About
# 65-90 s of wall time here at 20 s, 135 s with two more HIL checks running at once; 145 s at
# 24 s on the loaded 2-core machine.
# The boards' clock watchdog is 10 s here (--cmd-timeout): a loaded host stalls the whole guest
# for a second at times (seen: a 1 s gap tripped all 12 boards at 1 s), which is not the
# controller's fault; the cycle watchdog (20 SYNCs) still runs in simulated time.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/hil_lib.sh"
sim=${HYQ_SIM:-$BIN/hyq-sim}
[[ -x $sim && -x $BIN/hyqctl && -x $BIN/hyq-canmon ]] ||
  skip "$sim, $BIN/hyqctl or $BIN/hyq-canmon not built"
json_get "$("$sim" --list-options)" '"bus" in [o["name"] for o in d]' | grep -qx true ||
  fail "$sim has no --bus (its --list-options)"
seed=${TROT_SEED:-1} dur=${TROT_DURATION_S:-28} dist=${TROT_DISTANCE:-0.55}
rec=("$BIN/hyq-canrec" vcan0,vcan1,vcan2,vcan3,vcan4)
[[ ${TROT_CANDUMP:-0} == 1 || ! -x $BIN/hyq-canrec ]] && rec=(candump -L -r 16777216 vcan0 vcan1 vcan2 vcan3 vcan4)
hil_progs="hyq-canmon" # hyq-sim --bus is the boards
hil_guest() {
  local dump simpid ctl
  rm -f "$dir/sim.json" "$dir/sim.err" "$dir/ctl.out" "$dir/rec.err"
  echo 16777216 >/proc/sys/net/core/rmem_max 2>/dev/null
  "${rec[@]}" >"$dir/bus.log" 2>"$dir/rec.err" &
  dump=$!
  "$sim" --bus "socketcan://$buses?imu=vcan4" --seed "$seed" --obstacle-height 0.11 \
    --obstacle-distance "$dist" --obstacle-length 6 --duration "$dur" --cmd-timeout 10 \
    --truth-every 100 >"$dir/sim.json" 2>"$dir/sim.err" &
  simpid=$!
  sleep 0.5
  "$BIN/hyqctl" --hal "socketcan://$buses?pace=0&wait_us=500000&imu=vcan4" --autostart --no-rt \
    >"$dir/ctl.out" 2>&1 &
  ctl=$!
  wait $simpid; echo "hil: sim_exit=$?"
  kill -INT $ctl; wait $ctl; echo "hil: ctl_exit=$?"
  kill -INT $dump; wait $dump 2>/dev/null
  return 0
}
hil_scenario trot "$@"
hil_run 900; rc=$?
(( rc == 77 )) && exit 77 # uml-run said SKIP: why
cat "$dir/guest.out"
grep -h "uml-run:" "$dir/guest.out.console" 2>/dev/null
tail -n 3 "$dir/sim.err"
cat "$dir/rec.err"
grep "ticks" "$dir/ctl.out"
res=$(tail -n1 "$dir/sim.json")
echo "$res"
failed=0
json_expect "no cycle split, nothing dropped, no watchdog trip on the bus (hyq-sim's link.bus)" "$res" \
  'd["link"]["bus"]["cycles"] > 0 and d["link"]["bus"]["partial_cycles"] == 0 and d["link"]["bus"]["dropped"] == 0 and d["link"]["bus"]["wd_trips"] == 0'
grep -q "hyq-canrec:" "$dir/rec.err" &&
  expect "the recorder lost no frame" 'grep -q " 0 dropped by the kernel" "$dir/rec.err"'
"$BIN/hyq-canmon" --dump -p 0 -I "$dir/bus.log" >"$dir/canmon.dump"
tail -n1 "$dir/canmon.dump"
n=$(awk -v d="$dur" 'BEGIN {printf "%d", d * 1000}')
expect "the log holds the whole run: $n SYNCs on each of the 5 buses, every frame decodes" \
  '(( $(grep -c " SYNC " "$dir/canmon.dump") >= 5 * n )) &&
   [[ $(canmon_dropped "$dir/canmon.dump") == 0 ]]'
py=build/venv/bin/python
if [[ -x $py ]] && $py -c "import cantools" 2>/dev/null; then
  expect "DBC (cantools) agrees with the C codec on every frame, each on the bus its HyqBus names" \
    '$py tests/can/dbc_check.py hal/canbus/hyq.dbc "$dir/bus.log" "$dir/canmon.dump" vcan0,vcan1,vcan2,vcan3,vcan4'
else
  echo "note: cantools not in build/venv; DBC not checked (tools/deps.sh installs it)"
fi
# The same run over LCM on this host (same binaries and options, the sim:// HAL backend; a
# port of its own), and the in-process trial (hyq-trial: 1 s stand before the trot).
outcome() { # the verdict of a JSON line on stdin
  local line; line=$(grep '^{' | tail -n 1)
  json_get "$line" '"success %s, fell %s, feet on the platform %d" % (d["success"], d["fell"], d["feet_on_platform"])'
}
lcm_url="udpm://239.255.76.67:$((7700 + $$ % 200))?ttl=0"
"$sim" --lcm "$lcm_url" --seed "$seed" --obstacle-height 0.11 --obstacle-distance "$dist" \
  --obstacle-length 6 --duration "$dur" --cmd-timeout 10 --quiet >"$dir/lcm-sim.json" 2>&1 &
lsim=$!
sleep 0.3
"$BIN/hyqctl" --hal "sim://$lcm_url" --autostart --no-rt >"$dir/lcm-ctl.out" 2>&1 &
lctl=$!
wait "$lsim"
kill -INT "$lctl" 2>/dev/null; wait "$lctl" 2>/dev/null
echo "the same run over LCM (hyqctl + hyq-sim): $(outcome <"$dir/lcm-sim.json")"
if [[ -x $BIN/hyq-trial ]]; then
  echo "in-process trial, same seed and platform (hyq-trial): $("$BIN/hyq-trial" --quiet --seed "$seed" \
    --jitter 0.05 --obstacle-height 0.11 --obstacle-distance "$dist" --obstacle-length 6 \
    --duration "$dur" | outcome)"
fi
echo "over the bus: $(echo "$res" | outcome)"
json_expect "trot onto the platform: success" "$res" 'd["success"] is True'
exit "$failed"
