#!/usr/bin/env bash
# HIL on vcan: the boards' command watchdog at its default, 20 SYNCs / 50 ms (valve-emu started
# without --wd-*; docs/can-bus.md section 3), against three controller faults:
#   stop   commands stop from cycle 300, SYNC goes on (a controller whose command path hangs)
#   stale  commands go on from cycle 300 with the previous cycle's counter (out of sequence)
#   hang   hyqctl stops (SIGSTOP) 2 s into its run, wherever it is: no command, no SYNC (the
#          clock path)
# stop and stale are faults hyqctl cannot make: hyq-canfault (hyqctl's loop with the fault in the
# HAL's write) runs them.
# and the cycle path alone (stop-cycles, stale-cycles: the clock's limit raised to 10 s, so that
# a slow guest cannot hide the count behind the 50 ms). Graded from the candump log by
# tests/can/wd_grade.py: every board's EMCY 0x8250 at whichever limit comes first (the 21st
# SYNC after its last valid command: 20 went unanswered; or 50 ms of its clock, its own figure
# in the EMCY), exactly at the 21st SYNC in the -cycles runs; all 12 boards end in FAULT and the
# HAL in its safe state. Where the first EMCYs bring the HAL's safe state (NMT pre-operational
# to every bus) to a board before its own limit is up, that board passes so (wd_grade.py). A
# board that tripped while commands still flowed (a guest paused for more than 50 ms by the busy
# host: 5 of 11 runs on one machine had one), or boards with deadlines within 2 ms whose clock
# figures spread over more than the 10 ms slack while others tripped in time (the emulator paused
# between them: 61-68 ms figures beside 50 ms ones, 2 of 4 runs at a load of 4 on 2 cores), make
# the run inconclusive: it runs again, at most three times in all (three inconclusive: a fail).
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/hil_lib.sh"
hil_progs="valve-emu hyqctl hyq-canmon hyq-canfault"
# The guest: the five cases one after the other, each in $dir/CASE/ (HIL_CMDWD_CASES: a subset).
# One controller fault per run. stop, stale (hyq-canfault, from cycle 300: the SYNC with counter
# 301), hang (hyqctl stopped with SIGSTOP wherever it is, 2 s into the run): the default watchdog
# (no --wd-* option: 20 SYNCs / 50 ms); stop-cycles, stale-cycles: the cycle count alone (the
# clock's limit 10 s), which a slow guest (5-8 ms cycles seen here) would otherwise hide behind
# the 50 ms.
cmdwd_case() { # stop|stale|hang|stop-cycles|stale-cycles
  local sub=$1
  local fault=${sub%-cycles} wd=()
  [[ $sub == *-cycles ]] && wd=(--wd-ms 10000)
  sub_case "$sub"
  start_candump
  start_emu --gather-ms 1000 --idle-exit-ms 600 "${wd[@]}"
  sleep 0.3
  case $fault in
    stop | stale)
      "$HELPERS/hyq-canfault" --cycles 400 "--$fault-cmds-at" 300 "$(hil_url 2000000)" \
        >"$outdir/hal.out" 2>&1
      echo "hil: cmdwd_${sub}_canfault_exit=$?";;
    hang)
      "${hyqctl[@]}" --hal "$(hil_url 2000000)" >"$outdir/ctl.out" 2>&1 &
      local pid=$!
      sleep 2 # 250-2000 cycles here
      kill -STOP "$pid"; echo "hil: cmdwd_hang_stopped_at=$EPOCHREALTIME"
      sleep 0.5 # the boards' 50 ms, and time for the EMCYs to be recorded
      kill -KILL "$pid"; wait "$pid" 2>/dev/null
      echo "hil: cmdwd hang: hyqctl killed (SIGKILL) 0.5 s after it hung";;
    *) echo "hil: unknown cmdwd case $sub"; return 2;;
  esac
  finish; local rc=$?
  end_case
  return "$rc"
}
hil_guest() {
  local rc=0 sub
  for sub in ${HIL_CMDWD_CASES:-stop stale hang stop-cycles stale-cycles}; do
    cmdwd_case "$sub" || rc=1
  done
  return "$rc"
}
hil_scenario cmdwd "$@"
failed=0
run() { # -> grades every case of one guest run; 3: inconclusive
  hil_run; local rc=$? worst=0 g
  (( rc == 77 )) && exit 77 # uml-run said SKIP: why
  (( rc == 0 )) || { bad "scenario exit $rc"; return 1; }
  expect "the default watchdog is the documented one (20 SYNCs / 50 ms)" \
    'grep -q "watchdog 20 cycles / 50 ms" "$dir/stop/emu.out"'
  for sub in stop stale hang stop-cycles stale-cycles; do
    local d=$dir/$sub mode=limit wd_ms=50 last=300
    [[ $sub == hang ]] && mode=clock last=last # when it stopped: the log's last valid command
    [[ $sub == *-cycles ]] && mode=cycles wd_ms=10000
    echo "== $sub"
    "$BIN/hyq-canmon" --dump -p 0 -I "$d/bus.log" >"$d/canmon.dump"
    python3 tests/can/wd_grade.py "$d/canmon.dump" "$mode" "$last" 20 "$wd_ms"; g=$?
    (( g > worst )) && worst=$g
    if [[ $sub == hang ]]; then # a hung controller cannot put a board safe: every one trips
      expect "$sub: all 12 boards end in fault" \
        '[[ $(emu_states "$d") == "fault fault fault fault fault fault fault fault fault fault fault fault" ]]'
    else # or pre-operational where the HAL's safe state came first (wd_grade.py checks when)
      # (the IMU board has no command watchdog; the HAL's NMT puts it pre-operational)
      expect "$sub: all 12 boards end in fault or, put there by the HAL, pre-operational; the IMU's pre-operational" \
        '[[ $(emu_states "$d") =~ ^(fault|preop)( (fault|preop)){11}$ && " $(emu_states "$d") " == *" fault "* && $(emu_imu_state "$d") == preop ]]'
      expect "$sub: hyq-canfault ran its 400 ticks, exit 0" \
        '[[ $(guest_val "cmdwd_${sub}_canfault_exit") == 0 && $(ctl_result "$d/hal.out" stop) == cycles ]]'
      expect "$sub: the HAL saw it and latched its safe state" \
        '(( $(sc_val safe_latched "$d/hal.out") == 1 )) && grep -q "event 5: node [0-9]* (.*) in fault" "$d/hal.out"'
    fi
    if [[ $sub == stale* ]]; then
      expect "$sub: the boards counted the stale commands" \
        '(( $(emu_val "$d" stale) >= 12 ))'
    fi
  done
  return "$worst"
}
for attempt in 1 2 3; do
  run; rc=$?
  (( rc == 3 )) || break
  echo "note: inconclusive (a board tripped before the fault: guest paused)"
  (( attempt < 3 )) && { echo "note: running again"; failed=0; }
done
(( rc == 0 && failed == 0 )) || fail "command watchdog"
echo "ok: every valve safe within its default watchdog, by the cycle count and by the clock"
