#!/usr/bin/env bash
# The final HIL test: hyqctl trots onto the 11 cm platform with the robot on the joint bus.
# In UML (or on a kernel with vcan): hyq-sim --bus poses as the 12 valve boards and the IMU on
# vcan0..4 (lockstep on SYNC), hyqctl runs on the SocketCAN HAL backend, hyq-sim grades.
# TROT_SEED, TROT_DURATION_S.
# The boards' clock watchdog is 10 s here (--cmd-timeout): a loaded host stalls the whole guest
# for a second at times (seen: a 1 s gap tripped all 12 boards at 1 s), which is not the
# controller's fault; the cycle watchdog (20 SYNCs) still runs in simulated time.
set -u
. tests/can/hil_common.sh
sim=${HYQ_SIM:-$BIN/hyq-sim}
[[ -x $sim && -x $BIN/hyqctl ]] || { echo "SKIP: $sim or $BIN/hyqctl not built"; exit 77; }
"$sim" --help 2>&1 | grep -q -- "--bus" ||
  { echo "FAIL: $sim has no --bus"; exit 1; }
dir=$O/can-hil/trot
mkdir -p "$dir"
cat >"$dir/guest.sh" <<GUEST
set -u
buses=vcan0,vcan1,vcan2,vcan3
candump -L -r 16777216 vcan0 vcan1 vcan2 vcan3 vcan4 >"$dir/bus.log" 2>/dev/null &
dump=\$!
"$sim" --bus "socketcan://\$buses?imu=vcan4" --seed ${TROT_SEED:-1} --obstacle-height 0.11 \
  --obstacle-distance 0.65 --obstacle-length 6 --duration ${TROT_DURATION_S:-12} --cmd-timeout 10 \
  >"$dir/sim.json" 2>"$dir/sim.err" &
simpid=\$!
sleep 0.5
"$BIN/hyqctl" --hal "socketcan://\$buses?pace=0&wait_us=500000&imu=vcan4" --autostart --no-rt \
  >"$dir/ctl.out" 2>&1 &
ctl=\$!
wait \$simpid; echo "hyq-sim exit \$?"
kill -INT \$ctl; wait \$ctl; echo "hyqctl exit \$?"
kill -INT \$dump; wait \$dump 2>/dev/null
exit 0
GUEST
tools/can/uml-run.sh -n 5 -t 900 -o "$dir/guest.out" -- bash "$dir/guest.sh"; rc=$?
(( rc == 77 )) && exit 77
cat "$dir/guest.out"
tail -n 3 "$dir/sim.err"
grep "ticks" "$dir/ctl.out"
res=$(tail -n1 "$dir/sim.json")
echo "$res"
failed=0
expect "no cycle split, nothing dropped, no watchdog trip on the bus" \
  'grep -q "(0 partial), 0 frames dropped as unknown or malformed, 0 watchdog trips" "$dir/sim.err"'
expect "trot onto the platform: success" '[[ $res == *"\"success\": true"* ]]'
exit "$failed"
