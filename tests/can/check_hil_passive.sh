#!/usr/bin/env bash
# HIL on vcan: error-passive on a joint bus under hyqctl (standing; docs/can-bus.md section 6: a
# FAULT event at once, the safe state if the bus is still passive 100 cycles later, URL option
# passive=). The error frame a CAN controller's driver sends on the transition (CAN_ERR_CRTL,
# TX_PASSIVE) is injected on vcan1 mid-run:
#   stay     nothing follows: the safe state, 99-100 SYNCs after the error frame in the log (the
#            cycle it arrived in is the first of the 100), naming the bus
#   recover  error-active (CAN_ERR_CRTL_ACTIVE) follows 50 ms later: an INFO event, no safe
#            state (run with passive=1000: starting cansend twice takes 30-200 ms of a guest
#            that cycles at 1-8 ms)
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/hil_lib.sh"
# The guest: error-passive on vcan1 (the error frame a CAN controller's driver sends, injected):
# it stays (stay), or error-active follows at once (recover); each case in $dir/CASE/.
passive_case() { # stay|recover
  local sub=$1
  sub_case "$sub"
  start_candump
  start_emu --wd-ms 5000 --gather-ms 1000
  start_probe 30
  sleep 0.3
  # 1.5 s before and 2 s after the error frame: 100 cycles even at 20 ms a cycle
  # recover: passive=1000, so that starting cansend twice (30-200 ms here) stays well inside
  local u
  u=$(hil_url 2000000)
  [[ $sub == recover ]] && u="$u&passive=1000"
  "${hyqctl[@]}" --hal "$u" --duration 3.5 >"$outdir/ctl.out" 2>&1 &
  local pid=$!
  sleep 1.5
  # CAN_ERR_FLAG | CAN_ERR_CRTL, data[1] CAN_ERR_CRTL_TX_PASSIVE
  cansend vcan1 20000004#0020000000000000; echo "hil: passive_${sub}_cansend_passive_exit=$?"
  if [[ $sub == recover ]]; then # data[1] CAN_ERR_CRTL_ACTIVE: back to error-active
    sleep 0.05 # a few cycles (3-50 here) in error-passive
    cansend vcan1 20000004#0040000000000000; echo "hil: passive_${sub}_cansend_active_exit=$?"
  fi
  wait "$pid"; echo "hil: passive_${sub}_hyqctl_exit=$?"
  stop_probe
  finish; local rc=$?
  end_case
  return "$rc"
}
hil_guest() {
  local rc=0 sub
  for sub in stay recover; do
    passive_case "$sub" || rc=1
  done
  return "$rc"
}
hil_scenario passive "$@"
hil_run; rc=$?
(( rc == 77 )) && exit 77 # uml-run said SKIP: why
(( rc == 0 )) || fail "scenario exit $rc"
failed=0
val() { sc_val "$2" "$dir/$1/ctl.out"; }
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
    '[[ $(guest_val passive_${sub}_cansend_passive_exit) == 0 ]] && grep -q " ERROR class=0x004" "$dir/$sub/canmon.dump"'
  expect "$sub: hyqctl ran to its --duration, exit 0" \
    '[[ $(guest_val passive_${sub}_hyqctl_exit) == 0 && $(ctl_result "$dir/$sub/ctl.out" stop) == duration ]]'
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
expect "stay: no torque command after the NMT" 'no_torque_after_nmt "$dir/stay/canmon.dump"'
expect "recover: back to error-active said (INFO, on LCM), no safe state" \
  '(( $(probe_events 9 "bus vcan1: active" "$dir/recover/probe.out") == 1 && $(val recover safe_latched) == 0 ))'
expect "recover: passive for some cycles, fewer than its 1000 ($(val recover passive_cycles))" \
  '(( $(val recover passive_cycles) >= 1 && $(val recover passive_cycles) < 1000 ))'
expect "recover: no enter-preop NMT before the HAL closed (one per bus at close, IMU's too)" \
  '(( $(grep -c " NMT cmd=0x80 " "$dir/recover/canmon.dump") == 5 ))'
exit "$failed"
