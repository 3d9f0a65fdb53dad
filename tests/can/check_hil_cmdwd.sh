#!/usr/bin/env bash
# HIL on vcan: the boards' command watchdog at its default, 20 SYNCs / 50 ms (valve-emu started
# without --wd-*; docs/can-bus.md section 3), against three controller faults from cycle 300:
#   stop   commands stop, SYNC goes on (a controller whose command path hangs)
#   stale  commands go on with the previous cycle's counter (out of sequence)
#   hang   the controller hangs right after a SYNC: no command, no SYNC (the clock path)
# and the cycle path alone (stop-cycles, stale-cycles: the clock's limit raised to 10 s, so that
# a slow guest cannot hide the count behind the 50 ms). Graded from the candump log by
# tests/can/wd_grade.py: every board's EMCY 0x8250 at whichever limit comes first (the 21st
# SYNC after its last valid command: 20 went unanswered; or 50 ms of its clock, its own figure
# in the EMCY), exactly at the 21st SYNC in the -cycles runs; all 12 boards end in FAULT and the
# HAL in its safe state. Where the first EMCYs bring the HAL's safe state (NMT pre-operational
# to every bus) to a board before its own limit is up, that board passes so (wd_grade.py). A
# board that tripped while commands still flowed (a guest paused for more than 50 ms by the busy
# host: 5 of 11 runs on one machine had one) makes the run inconclusive: it runs again, at most
# three times in all.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/hil_lib.sh"
# The guest: the five cases one after the other, each in $dir/CASE/ (HIL_CMDWD_CASES: a subset).
# One controller fault per run, from cycle 300 (the SYNC with counter 301). stop, stale, hang: the
# default watchdog (no --wd-* option: 20 SYNCs / 50 ms); stop-cycles, stale-cycles: the cycle
# count alone (the clock's limit 10 s), which a slow guest (5-8 ms cycles seen here) would
# otherwise hide behind the 50 ms.
cmdwd_case() { # stop|stale|hang|stop-cycles|stale-cycles
  local sub=$1 base=$outdir
  local fault=${sub%-cycles} wd=()
  [[ $sub == *-cycles ]] && wd=(--wd-ms 10000)
  outdir=$base/$sub
  mkdir -p "$outdir"
  rm -f "$outdir"/bus.log "$outdir"/emu.out "$outdir"/hal.out
  start_candump
  start_emu --gather-ms 1000 --idle-exit-ms 600 "${wd[@]}"
  sleep 0.3
  case $fault in
    stop | stale)
      "$HELPERS/hyq-canhal" --cycles 400 --timeout-us 2000000 "--$fault-cmds-at" 300 "$url" \
        >"$outdir/hal.out" 2>&1
      echo "hil: cmdwd_${sub}_canhal_exit=$?";;
    hang)
      # emptied first: the loop below polls it, and the shell may open it for the background
      # program only after the first poll (the last run's "hanging at cycle" would end it)
      : >"$outdir/hal.out"
      "$HELPERS/hyq-canhal" --cycles 1000000000 --timeout-us 2000000 --hang-at 300 "$url" \
        >"$outdir/hal.out" 2>&1 &
      local pid=$! k
      for ((k = 0; k < 200; k++)); do # until it hangs (300 cycles: 0.3-2.5 s here), 20 s at most
        grep -q "hanging at cycle" "$outdir/hal.out" 2>/dev/null && break
        sleep 0.1
      done
      sleep 0.5 # the boards' 50 ms, and time for the EMCYs to be recorded
      kill -KILL "$pid"; wait "$pid" 2>/dev/null
      echo "hil: cmdwd hang: hyq-canhal killed (SIGKILL) 0.5 s after it hung";;
    *) echo "hil: unknown cmdwd case $sub"; return 2;;
  esac
  finish; local rc=$?
  outdir=$base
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
    local d=$dir/$sub mode=limit wd_ms=50
    [[ $sub == hang ]] && mode=clock
    [[ $sub == *-cycles ]] && mode=cycles wd_ms=10000
    echo "== $sub"
    "$BIN/hyq-canmon" --dump -p 0 -I "$d/bus.log" >"$d/canmon.dump"
    python3 tests/can/wd_grade.py "$d/canmon.dump" "$mode" 300 20 "$wd_ms"; g=$?
    (( g > worst )) && worst=$g
    if [[ $sub == hang ]]; then # a hung controller cannot put a board safe: every one trips
      expect "$sub: all 12 boards end in fault" \
        '[[ $(emu_states "$d") == "fault fault fault fault fault fault fault fault fault fault fault fault" ]]'
    else # or pre-operational where the HAL's safe state came first (wd_grade.py checks when)
      expect "$sub: all 12 boards end in fault or, put there by the HAL, pre-operational" \
        '[[ $(emu_states "$d") =~ ^(fault|preop)( (fault|preop)){11}$ && " $(emu_states "$d") " == *" fault "* ]]'
    fi
    if [[ $sub != hang ]]; then
      expect "$sub: the HAL saw it and latched its safe state" \
        '[[ $(kv "$d/hal.out" safe) == 1 ]] && grep -q "in fault" "$d/hal.out"'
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
