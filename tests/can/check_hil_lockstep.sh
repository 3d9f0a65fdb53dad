#!/usr/bin/env bash
# HIL on vcan: the SocketCAN HAL backend against valve-emu, 4 joint buses and the IMU board
# on a fifth, HIL_CYCLES (3000) cycles in lockstep: no missed cycle, no timeout, PD holds the stand pose, bus statistics
# arrive on LCM; a NaN command (cycle 1500) is refused and the bus carries SAFE instead; the
# candump log decodes with the DBC (cantools) to the same values as the C codec.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/hil_lib.sh"
hil_imu=1
hil_guest() {
  start_candump
  start_emu --wd-ms 5000 --gather-ms 1000
  sleep 0.3 # both sockets bound before the first NMT
  "$HELPERS/hyq-canhal" --cycles "${HIL_CYCLES:-3000}" --timeout-us 2000000 --nan-at 1500 "$url" >"$outdir/hal.out" 2>&1
  echo "hil: hyq_canhal_exit=$?"
  finish
}
hil_scenario lockstep "$@"
hil_run; rc=$?
(( rc == 77 )) && exit 77 # uml-run said SKIP: why
(( rc == 0 )) || { cat "$dir/hal.out" "$dir/emu.out"; fail "scenario exit $rc"; }
failed=0
n=${HIL_CYCLES:-3000}
tail -n1 "$dir/hal.out"
expect "all $n cycles" '(( $(hal_val cycles) == n ))'
expect "no missed cycle" '(( $(hal_val missed) == 0 && $(hal_val timeouts) == 0 ))'
expect "no stale or foreign frame, no kernel drop" \
  '(( $(hal_val seq_errors) == 0 && $(hal_val foreign) == 0 && $(hal_val rx_overflow) == 0 ))'
expect "no safe state" '(( $(hal_val safe) == 0 ))'
expect "NaN command refused once" '(( $(hal_val refused) == 1 && $(hal_val hal_refused) == 1 ))'
expect "PD holds the stand pose within 0.05 rad" \
  'awk -v e="$(hal_val q_err_max_rad)" "BEGIN {exit !(e < 0.05)}"'
expect "bus statistics on LCM (10 per 1000 cycles)" '(( $(hal_val lcm_stats) >= n / 100 - 2 ))'
expect "measured load <= worst-case budget 72.7 %" \
  'awk -v l="$(hal_val max_load_pct)" "BEGIN {exit !(l > 30 && l <= 72.7)}"'
expect "IMU sample arrives: roll 0.05 sin(1.3 t), its rate, gravity in the trunk frame" \
  'awk -v t="$(hal_val t_s)" -v r="$(hal_val imu_roll_rad)" -v g="$(hal_val imu_gyro_x)" \
       -v ay="$(hal_val imu_acc_y)" -v az="$(hal_val imu_acc_z)" "BEGIN {
     rr = 0.05 * sin(1.3 * t); e1 = r - rr; e2 = g - 0.065 * cos(1.3 * t); e3 = ay - 9.81 * sin(rr)
     exit !(t > 2.9 && e1 * e1 < 4e-8 && e2 * e2 < 1e-6 && e3 * e3 < 1e-4 && az > 9.7 && az < 9.82)}"'
expect "emulator stepped $n cycles, none partial, no watchdog trip" \
  '(( $(emu_val cycles) == n && $(emu_val partial) == 0 && $(emu_val wd_trips) == 0 ))'
# The log, decoded by the C codec and by the DBC.
"$BIN/hyq-canmon" --dump -p 0 -I "$dir/bus.log" >"$dir/canmon.dump"
tail -n1 "$dir/canmon.dump"
expect "SYNC on 5 buses every cycle" \
  '(( $(grep -c " SYNC " "$dir/canmon.dump") == 5 * n ))'
expect "12 state frames per cycle" '(( $(grep -c " STATE " "$dir/canmon.dump") == 12 * n ))'
expect "3 IMU frames per cycle" '(( $(grep -c " IMU_" "$dir/canmon.dump") == 3 * n ))'
expect "nothing dropped" '[[ $(canmon_dropped "$dir/canmon.dump") == 0 ]]'
# the refused NaN cycle: its 12 commands SAFE, and 12 more from hal_close; the rest torque
expect "the NaN cycle went out as 12 SAFE commands (+12 at close)" \
  '(( $(grep -c " CMD .* mode=0 " "$dir/canmon.dump") == 24 ))'
py=build/venv/bin/python
if [[ -x $py ]] && $py -c "import cantools" 2>/dev/null; then
  expect "DBC agrees with the C codec on every frame, each on the bus its HyqBus names" \
    '$py tests/can/dbc_check.py hal/canbus/hyq.dbc "$dir/bus.log" "$dir/canmon.dump" vcan0,vcan1,vcan2,vcan3,vcan4'
  $py -m cantools decode hal/canbus/hyq.dbc <"$dir/bus.log" >"$dir/cantools.out" 2>&1
  expect "cantools decode: every frame known" \
    '! grep -qi "unknown\|error" "$dir/cantools.out" && (( $(grep -c "STATE_" "$dir/cantools.out") == 12 * n ))'
else
  echo "note: cantools not in build/venv; DBC not checked (tools/deps.sh installs it)"
fi
grep -h "open took\|guest up\|ran " "$dir/hal.out" "$dir/guest.out.console" 2>/dev/null
exit "$failed"
