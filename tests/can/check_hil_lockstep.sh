#!/usr/bin/env bash
# HIL on vcan: hyqctl on the SocketCAN HAL backend against valve-emu, 4 joint buses and the IMU
# board on a fifth, HIL_CYCLES (3000) ticks in lockstep (hyqctl --cycles; ctl idle: its stand):
# no missed cycle, no timeout, the stand holds the stand pose, the states come back echoed on
# LCM with the IMU's sample, bus statistics arrive on LCM; the candump log decodes with the DBC
# (cantools) to the same values as the C codec. Then a NaN command (hyq-canfault, cycle 200:
# hyqctl never makes one) is refused as a whole and the bus carries SAFE instead.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/hil_lib.sh"
hil_progs="valve-emu hyqctl hyq-canmon hyq-lcm-probe hyq-canfault"
# lockstep's second run: the NaN command, refused by the backend as a whole ($dir/nan/).
nan_case() {
  sub_case nan
  start_candump
  start_emu --wd-ms 5000 --gather-ms 1000
  sleep 0.3
  "$HELPERS/hyq-canfault" --cycles 400 --nan-at 200 "$(hil_url 2000000)" >"$outdir/hal.out" 2>&1
  echo "hil: nan_canfault_exit=$?"
  finish; local rc=$?
  end_case
  return "$rc"
}
hil_guest() {
  start_candump
  start_emu --wd-ms 5000 --gather-ms 1000
  start_probe 600
  sleep 0.3 # both sockets bound before the first NMT
  "${hyqctl[@]}" --hal "$(hil_url 2000000)" --cycles "${HIL_CYCLES:-3000}" >"$outdir/ctl.out" 2>&1
  echo "hil: hyqctl_exit=$?"
  stop_probe
  finish || return 1
  nan_case
}
hil_scenario lockstep "$@"
hil_run; rc=$?
(( rc == 77 )) && exit 77 # uml-run said SKIP: why
(( rc == 0 )) || { cat "$dir/ctl.out" "$dir/emu.out"; fail "scenario exit $rc"; }
failed=0
n=${HIL_CYCLES:-3000}
r=$dir/ctl.out
grep "^hyqctl: result" "$r"
grep "^bus_stats\|^last_state" "$dir/probe.out"
expect "hyqctl ran its $n ticks and stopped by itself, exit 0" \
  '(( $(ctl_result "$r" ticks) == n && $(ctl_result "$r" stale_ticks) == 0 )) && [[ $(guest_val hyqctl_exit) == 0 && $(ctl_result "$r" stop) == cycles ]]'
expect "all $n cycles, no missed cycle (a tick on every SYNC: no timeout)" \
  '(( $(sc_val cycles) == n && $(sc_val missed_cycles) == 0 ))'
expect "every state read and answered: $n states, $n commands, none answering another state" \
  '(( $(ctl_result "$r" hal.states_read) == n && $(ctl_result "$r" hal.cmds_sent) == n && $(ctl_result "$r" hal.cmd_seq_mismatch) == 0 ))'
expect "no stale or foreign frame, no kernel drop" \
  '(( $(sc_val seq_errors) == 0 && $(ctl_result "$r" hal.states_dropped) == 0 && $(sc_val rx_overflow) == 0 ))'
expect "no safe state, nothing refused" \
  '(( $(sc_val safe_latched) == 0 && $(ctl_result "$r" hal.cmds_refused) == 0 )) && ! grep -q "event 5:" "$r"'
# The toy model has no gravity: the stand's gravity feed-forward holds it off the pose by
# tau_g / kp (0.12 rad measured), where it comes to rest slowly (|qd| 0.02 rad/s at 3 s); a loop
# closed on wrong or stale states would oscillate or run into a stop.
expect "the stand holds: at rest (|qd| < 0.05 rad/s) within 0.2 rad of the stand pose (the last state, echoed on LCM)" \
  'awk -v e="$(probe_val last_state q_err_max_rad)" -v v="$(probe_val last_state qd_max_rad_s)" "BEGIN {exit !(e != \"\" && e < 0.2 && v < 0.05)}"'
expect "bus statistics on LCM (10 per 1000 cycles)" '(( $(probe_val bus_stats n) >= n / 100 - 2 ))'
expect "measured load <= worst-case budget 72.7 %" \
  'awk -v l="$(probe_val bus_stats max_load_pct)" "BEGIN {exit !(l > 30 && l <= 72.7)}"'
expect "IMU sample arrives: roll 0.05 sin(1.3 t), its rate, gravity in the trunk frame" \
  'awk -v t="$(probe_val last_state t_s)" -v r="$(probe_val last_state imu_roll_rad)" \
       -v g="$(probe_val last_state imu_gyro_x)" -v ay="$(probe_val last_state imu_acc_y)" \
       -v az="$(probe_val last_state imu_acc_z)" -v n=$n "BEGIN {
     rr = 0.05 * sin(1.3 * t); e1 = r - rr; e2 = g - 0.065 * cos(1.3 * t); e3 = ay - 9.81 * sin(rr)
     exit !(t > n / 1000 - 0.1 && e1 * e1 < 4e-8 && e2 * e2 < 1e-6 && e3 * e3 < 1e-4 && az > 9.7 && az < 9.82)}"'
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
# every cycle's 12 commands torque (ctl's stand); SAFE only at the end: loop_finish's hal_safe
# and hal_close's
expect "12 torque commands a cycle, SAFE only at the end (12 + 12)" \
  '(( $(grep -c " CMD .* mode=1 " "$dir/canmon.dump") == 12 * n && $(grep -c " CMD .* mode=0 " "$dir/canmon.dump") == 24 ))'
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
# The NaN command: refused whole by the backend (SAFE for that cycle), then hal_safe by the loop
# (a failed write), so 24 SAFE commands in the NaN cycle, 24 more at the end; no safe state.
d=$dir/nan
"$BIN/hyq-canmon" --dump -p 0 -I "$d/bus.log" >"$d/canmon.dump"
grep "a NaN command\|^hyq-canfault: result" "$d/hal.out"
expect "nan: said, refused once by the backend, the loop's write failed once" \
  'grep -q "a NaN command (tau_ff of joint 4) from cycle 200" "$d/hal.out" && [[ $(guest_val nan_canfault_exit) == 0 ]] && (( $(ctl_result "$d/hal.out" hal.cmds_refused) == 1 && $(ctl_result "$d/hal.out" hal_write_errors) == 1 ))'
expect "nan: its cycle went out as 24 SAFE commands (+24 at the end), no safe state" \
  'awk "/ SYNC / && \$2 == \"vcan0\" { c = \$4 } / CMD .* mode=0 / { n[c]++; all++ } END { for (k in n) if (k != c) { cyc++; if (n[k] != 24) bad = 1 } exit !(cyc == 1 && !bad && all == 48) }" "$d/canmon.dump" && (( $(sc_val safe_latched "$d/hal.out") == 0 ))'
expect "nan: the refused cycle was cycle 200 (SYNC counter 201)" \
  'awk "/ SYNC / && \$2 == \"vcan0\" { c = \$4 } / CMD .* mode=0 / && !f { f = c } END { exit !(f == \"counter=201\") }" "$d/canmon.dump"'
grep -h "open took\|guest up\|ran " "$dir/guest.out.console" 2>/dev/null
exit "$failed"
