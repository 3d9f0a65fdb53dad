#!/usr/bin/env bash
# Guest side of the HIL checks: runs one scenario on vcan0..3, the IMU board on vcan4 (inside
# User-mode Linux or on a kernel with vcan; tools/can/uml-run.sh provides the interfaces). The
# controller is hyqctl itself, as a user runs it (ctl idle: its stand; --cycles N: N ticks on
# a new state, the lockstep's simulated time), except where a controller fault is the point
# (hyq-canfault: hyqctl's loop with a fault in the HAL's write). Writes into OUTDIR:
#   bus.log    candump -L of all buses       emu.out    valve-emu stdout+stderr
#   ctl.out    hyqctl's stderr (its events, the loop's and the backend's counters at exit)
#   probe.out  hyq-lcm-probe on the guest's LCM: events, bus statistics, the last echoed state
#   hal.out    hyq-canfault's stderr (cmdwd stop/stale, lockstep's nan/)
# The check scripts grade these on the host.
#   hil_scenario.sh lockstep|watchdog|lostnode|flood|busoff|cmdwd|ifdown|passive|txerr|frozen OUTDIR
# flood replays OUTDIR/flood.log (tests/can/flood_gen.py; check_hil_flood.sh writes it).
# lockstep, cmdwd and passive run several controllers one after the other, each in
# OUTDIR/CASE/ with its own emulator and log (lockstep: hyqctl in OUTDIR, the NaN command in
# OUTDIR/nan/).
# The IMU board is on in every scenario: with the legs moving and the IMU reading the same
# identity forever, ctl would rightly take the IMU for frozen and go safe (plaus_).
set -u
name=$1 outdir=$2
BIN=${BIN:-${O:-build}/bin}
HELPERS=${O:-build}/tests/helpers # hyq-canfault, hyq-lcm-probe: test helpers
buses=vcan0,vcan1,vcan2,vcan3
lcm="udpm://239.255.76.67:7667?ttl=0" # the guest's: hyqctl's and the backend's default
imu=(--imu vcan4)
# url WAIT_US: the HAL URL; lockstep with the emulator (pace=0), hal_wait's timeout at least
# WAIT_US (a loaded guest answers in 1-10 ms, later than a 1 kHz controller's own timeout)
url() { echo "socketcan://$buses?pace=0&wait_us=$1&imu=vcan4"; }
mkdir -p "$outdir"
rm -f "$outdir"/bus.log "$outdir"/emu.out "$outdir"/ctl.out "$outdir"/hal.out "$outdir"/probe.out

for b in "$BIN/valve-emu" "$BIN/hyqctl" "$HELPERS/hyq-canfault" "$HELPERS/hyq-lcm-probe" \
  "$(command -v candump)"; do
  [[ -x $b ]] || { echo "hil: missing $b"; exit 1; }
done

start_emu() { # extra valve-emu options
  "$BIN/valve-emu" --idle-exit-ms 1500 "${imu[@]}" "$@" "$buses" >"$outdir/emu.out" 2>&1 &
  emu_pid=$!
}
start_candump() { # a large receive buffer: UML stalls when the host is busy
  echo 16777216 >/proc/sys/net/core/rmem_max 2>/dev/null
  # hyq-canrec drains its socket on SIGINT; candump, killed while a loaded guest had it behind,
  # lost the tail of the log (half of the frames, seen here). HIL_CANDUMP=1: candump itself.
  if [[ ${HIL_CANDUMP:-0} == 1 || ! -x $BIN/hyq-canrec ]]; then
    candump -L -r 16777216 vcan0,0:0,#FFFFFFFF vcan1,0:0,#FFFFFFFF vcan2 vcan3 vcan4 >"$outdir/bus.log" 2>"$outdir/candump.err" &
  else
    "$BIN/hyq-canrec" -e vcan0,vcan1,vcan2,vcan3,vcan4 >"$outdir/bus.log" 2>"$outdir/candump.err" &
  fi
  dump_pid=$!
}
start_probe() { # SECONDS: what hyqctl and the backend say on LCM (stopped by stop_probe)
  "$HELPERS/hyq-lcm-probe" --lcm "$lcm" --duration "$1" >"$outdir/probe.out" 2>&1 &
  probe_pid=$!
}
stop_probe() {
  sleep 0.2 # the last messages (the exit's event, the echoed safe command)
  kill -TERM "$probe_pid" 2>/dev/null; wait "$probe_pid"
}
finish() { # waits for the emulator (idle exit), stops candump
  wait "$emu_pid"; emu_rc=$?
  sleep 0.2
  kill -INT "$dump_pid" 2>/dev/null; wait "$dump_pid" 2>/dev/null
  echo "hil: valve-emu exit $emu_rc"
  # the recorder's own losses (kernel drops): the log checks cannot hold then, say why
  grep -h "dropped by the kernel" "$outdir/candump.err" 2>/dev/null | sed 's/^/hil: recorder: /' 
  return "$emu_rc"
}
# hyqctl on the bus: the user's program, as a user runs it (--no-rt: the guest has one CPU). An
# array, not a function: a function in the background would be a subshell, and $! its pid.
hyqctl=("$BIN/hyqctl" --no-rt)
# sub-case CASE: OUTDIR/CASE/ for what follows, emptied (back with end_case)
sub_case() {
  base=$outdir outdir=$outdir/$1
  mkdir -p "$outdir"
  rm -f "$outdir"/bus.log "$outdir"/emu.out "$outdir"/ctl.out "$outdir"/hal.out "$outdir"/probe.out
}
end_case() { outdir=$base; }

# Without forking (a fork and exec costs 10-20 ms of the guest's one CPU, long enough to stall
# the loop under test): CPU time (user + system, clock ticks) of a process so far into $ticks,
# $EPOCHREALTIME (bash) is the wall clock, the clock of the log's stamps.
cpu_ticks() { local f; read -r -a f <"/proc/$1/stat" 2>/dev/null && ticks=$((f[13] + f[14])) || ticks=-1; }
# voluntary and involuntary context switches so far into $vcs and $ics: a process that blocks
# (poll) between cycles switches voluntarily; a spinning one is preempted
ctx_sw() {
  local k v
  vcs=-1 ics=-1
  while read -r k v; do
    case $k in voluntary_ctxt_switches:) vcs=$v;; nonvoluntary_ctxt_switches:) ics=$v;; esac
  done <"/proc/$1/status"
}

# The boards' command watchdog: one controller fault per run. stop, stale (hyq-canfault, from
# cycle 300: the SYNC with counter 301), hang (hyqctl stopped with SIGSTOP wherever it is, 2 s
# into the run): the default watchdog (no --wd-* option: 20 SYNCs / 50 ms); stop-cycles,
# stale-cycles: the cycle count alone (the clock's limit 10 s), which a slow guest (5-8 ms
# cycles seen here) would otherwise hide behind the 50 ms.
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
      "$HELPERS/hyq-canfault" --cycles 400 "--$fault-cmds-at" 300 "$(url 2000000)" \
        >"$outdir/hal.out" 2>&1
      echo "hil: cmdwd $sub: hyq-canfault exit $?";;
    hang)
      "${hyqctl[@]}" --hal "$(url 2000000)" >"$outdir/ctl.out" 2>&1 &
      local pid=$!
      sleep 2 # 250-2000 cycles here
      kill -STOP "$pid"; echo "hil: cmdwd hang: hyqctl stopped (SIGSTOP) at $EPOCHREALTIME"
      sleep 0.5 # the boards' 50 ms, and time for the EMCYs to be recorded
      kill -KILL "$pid"; wait "$pid" 2>/dev/null
      echo "hil: cmdwd hang: hyqctl killed (SIGKILL) 0.5 s after it hung";;
    *) echo "hil: unknown cmdwd case $sub"; return 2;;
  esac
  finish; local rc=$?
  end_case
  return "$rc"
}

# Error-passive on vcan1 (the error frame a CAN controller's driver sends, injected): it stays
# (stay), or error-active follows at once (recover).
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
  u=$(url 2000000)
  [[ $sub == recover ]] && u="$u&passive=1000"
  "${hyqctl[@]}" --hal "$u" --duration 3.5 >"$outdir/ctl.out" 2>&1 &
  local pid=$!
  sleep 1.5
  # CAN_ERR_FLAG | CAN_ERR_CRTL, data[1] CAN_ERR_CRTL_TX_PASSIVE
  cansend vcan1 20000004#0020000000000000; echo "hil: passive $sub: cansend passive exit $?"
  if [[ $sub == recover ]]; then # data[1] CAN_ERR_CRTL_ACTIVE: back to error-active
    sleep 0.05 # a few cycles (3-50 here) in error-passive
    cansend vcan1 20000004#0040000000000000; echo "hil: passive $sub: cansend active exit $?"
  fi
  wait "$pid"; echo "hil: passive $sub: hyqctl exit $?"
  stop_probe
  finish; local rc=$?
  end_case
  return "$rc"
}

# lockstep's second run: the NaN command, refused by the backend as a whole (OUTDIR/nan/).
nan_case() {
  sub_case nan
  start_candump
  start_emu --wd-ms 5000 --gather-ms 1000
  sleep 0.3
  "$HELPERS/hyq-canfault" --cycles 400 --nan-at 200 "$(url 2000000)" >"$outdir/hal.out" 2>&1
  echo "hil: nan: hyq-canfault exit $?"
  finish; local rc=$?
  end_case
  return "$rc"
}

case $name in
  cmdwd | passive)
    rc=0
    if [[ $name == cmdwd ]]; then cases=${HIL_CMDWD_CASES:-stop stale hang stop-cycles stale-cycles}; else cases="stay recover"; fi
    for sub in $cases; do
      "${name}_case" "$sub" || rc=1
    done
    exit "$rc";;
esac

start_candump
# Lockstep runs on simulated time; wall-clock limits are generous because a busy host stalls
# the guest for 100+ ms (measured). The watchdog scenario uses 250 ms.
case $name in
  watchdog) start_emu --wd-ms 250 --gather-ms 1000;;
  lostnode) start_emu --wd-ms 5000 --gather-ms 1000 --mute 4@1000;;
  # vcan2 goes down: the emulator stops waiting for its SYNC once its socket says so (as the
  # boards of the other buses would not wait on a real robot). The boards' clock watchdog at
  # 250 ms as in the watchdog scenario: this guest stalls for 50+ ms at times (seen: the
  # boards of the bus last written tripped at 50 ms before anything was injected).
  ifdown) start_emu --wd-ms 250 --gather-ms 1000;;
  # joint 4 (rf_hfe) freezes 600 cycles into the run (0.6 s of trot: a step of the 1.7 Hz gait)
  frozen) start_emu --wd-ms 5000 --gather-ms 1000 --freeze 4@600;;
  # vcan1's queue fills: the emulator's cycle then waits 50 ms for a SYNC that does not come
  txerr) start_emu --wd-ms 5000 --gather-ms 50;;
  *) start_emu --wd-ms 5000 --gather-ms 1000;;
esac
sleep 0.3 # both sockets bound before the first NMT
case $name in
  lockstep)
    start_probe 600
    "${hyqctl[@]}" --hal "$(url 2000000)" --cycles "${HIL_CYCLES:-3000}" >"$outdir/ctl.out" 2>&1
    echo "hil: hyqctl exit $?"
    stop_probe
    finish || exit 1
    nan_case
    exit
    ;;
  watchdog)
    "${hyqctl[@]}" --hal "$(url 200000)" >"$outdir/ctl.out" 2>&1 &
    ctl_pid=$!
    sleep 1.5
    kill -KILL "$ctl_pid"; wait "$ctl_pid" 2>/dev/null
    echo "hil: hyqctl killed (SIGKILL) after 1.5 s"
    ;;
  lostnode)
    start_probe 600
    "${hyqctl[@]}" --hal "$(url 200000)" --cycles 2000 >"$outdir/ctl.out" 2>&1
    echo "hil: hyqctl exit $?"
    stop_probe
    ;;
  flood)
    "${hyqctl[@]}" --hal "$(url 2000000)" --cycles 3000 >"$outdir/ctl.out" 2>&1 &
    ctl_pid=$!
    sleep 0.3
    # the junk of tests/can/flood_gen.py (written by check_hil_flood.sh), at its own pace:
    # random ids, lengths and data on vcan0 (no valid NMT/SYNC, no valid fault report of a
    # node on its own bus), node 2's state id on its bus, node 1's state id on vcan2
    canplayer -I "$outdir/flood.log" &
    g1=$!
    wait "$ctl_pid"; echo "hil: hyqctl exit $?"
    wait "$g1"; echo "hil: canplayer exit $?"
    ;;
  busoff) # 2 s before the error frame, 2 s after (1500 cycles took 1.8 s here: done before it)
    start_probe 30
    "${hyqctl[@]}" --hal "$(url 2000000)" --duration 4 >"$outdir/ctl.out" 2>&1 &
    ctl_pid=$!
    sleep 2
    # what a controller's driver reports on bus-off (CAN_ERR_FLAG | CAN_ERR_BUSOFF), injected
    cansend vcan1 20000040#0000000000000000; echo "hil: cansend bus-off exit $?"
    wait "$ctl_pid"; echo "hil: hyqctl exit $?"
    stop_probe
    ;;
  ifdown)
    ctl_url=$(url 500000)
    "${hyqctl[@]}" --hal "$ctl_url" --autostart --duration 30 >"$outdir/ctl.out" 2>&1 &
    ctl_pid=$!
    start_probe 40
    sleep 1 # trotting
    cpu_ticks "$ctl_pid"; cp=$ticks; cpu_ticks "$emu_pid"; ep=$ticks; tp=$EPOCHREALTIME
    sleep 2
    cpu_ticks "$ctl_pid"; c0=$ticks; cpu_ticks "$emu_pid"; e0=$ticks; t0=$EPOCHREALTIME
    ctx_sw "$ctl_pid"; cv0=$vcs ci0=$ics; ctx_sw "$emu_pid"; ev0=$vcs ei0=$ics
    ip link set vcan2 down; echo "hil: vcan2 down (ip exit $?) at $t0"
    echo "hil: ip link set down returned at $EPOCHREALTIME"
    sleep 2
    cpu_ticks "$ctl_pid"; c1=$ticks; cpu_ticks "$emu_pid"; e1=$ticks; t1=$EPOCHREALTIME
    ctx_sw "$ctl_pid"; cv1=$vcs ci1=$ics; ctx_sw "$emu_pid"; ev1=$vcs ei1=$ics
    echo "hil: ctx switches while down: hyqctl voluntary $((cv1 - cv0)) involuntary $((ci1 - ci0)) valve-emu voluntary $((ev1 - ev0)) involuntary $((ei1 - ei0))"
    # CPU ticks (1/CLK_TCK s) in the 2 s before and the 2 s while it is down, with the windows'
    # times: the check divides by the cycles the log shows in each (a busy loop burns CPU
    # without cycles)
    echo "hil: cpu: clk_tck $(getconf CLK_TCK) before $tp $t0 hyqctl $((c0 - cp)) valve-emu $((e0 - ep)) down $t0 $t1 hyqctl $((c1 - c0)) valve-emu $((e1 - e0))"
    kill -0 "$ctl_pid" 2>/dev/null && echo "hil: hyqctl alive after 2 s down"
    ip link set vcan2 up; echo "hil: vcan2 up (ip exit $?) at $EPOCHREALTIME"
    sleep 1
    # the operator: stop, then start (the way out of ctl's own safe state)
    "$BIN/hyq-gait" stop --wait >"$outdir/gait_stop.out" 2>&1; echo "hil: hyq-gait stop exit $?"
    sleep 0.5
    "$BIN/hyq-gait" start --wait >"$outdir/gait_start.out" 2>&1; echo "hil: hyq-gait start exit $?"
    echo "hil: operator stop/start done at $EPOCHREALTIME"
    sleep 1
    kill -TERM "$ctl_pid"; wait "$ctl_pid"; echo "hil: hyqctl exit $? (SIGTERM)"
    # the documented way out: a new hyqctl (hal_open resets and starts every node)
    echo "hil: restart at $EPOCHREALTIME"
    "${hyqctl[@]}" --hal "$ctl_url" --autostart --duration 3 >"$outdir/ctl2.out" 2>&1
    echo "hil: second hyqctl exit $?"
    kill -TERM "$probe_pid"; wait "$probe_pid"
    ;;
  frozen)
    start_probe 60
    sleep 0.2
    # trotting from the start; the board freezes at cycle 600 and stays frozen. The run ends
    # 1 s after the first safe state (or after 60 s: the guest cycles at 1-12 ms here). ctl.out
    # emptied first: the loop polls it before the background hyqctl may have truncated it, and
    # the last run's "event 7:" ended the run at once (2 of 3 reruns failed so).
    : >"$outdir/ctl.out"
    "${hyqctl[@]}" --hal "$(url 500000)" --autostart --duration 60 >"$outdir/ctl.out" 2>&1 &
    ctl_pid=$!
    for ((k = 0; k < 600; k++)); do
      grep -q "event 7:" "$outdir/ctl.out" 2>/dev/null && break
      sleep 0.1
    done
    sleep 1
    kill -TERM "$ctl_pid"; wait "$ctl_pid"; echo "hil: hyqctl exit $? (SIGTERM)"
    kill -TERM "$probe_pid"; wait "$probe_pid"
    ;;
  txerr)
    "${hyqctl[@]}" --hal "$(url 2000000)" --duration 4 >"$outdir/ctl.out" 2>&1 &
    ctl_pid=$!
    sleep 2
    # The controller's transmit queue on vcan1 as a saturated bus leaves it: its frames (NMT
    # 0x000, SYNC 0x080, CMD 0x200-0x27f, classified by CAN id) leave at 62 a second (8 kbit/s
    # of 16-byte frames), 4 may wait, the rest is refused with ENOBUFS. The boards' frames
    # share the vcan but not that queue (on a real bus each node has its own controller).
    read -r _ _ moddir _ <build/uml/.choice 2>/dev/null || moddir=/nonexistent
    for m in sch_tbf sch_prio cls_basic em_canid; do
      [[ -d /sys/module/$m ]] || busybox insmod "$moddir/net/sched/$m.ko" || echo "hil: insmod $m failed"
    done
    tc qdisc add dev vcan1 root handle 1: prio bands 2 priomap 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 &&
      tc qdisc add dev vcan1 parent 1:2 handle 20: tbf rate 8kbit burst 64 limit 64 &&
      tc filter add dev vcan1 parent 1: basic \
        match 'canid(sff 0x000:0x7ff sff 0x080:0x7ff sff 0x200:0x780)' flowid 1:2
    echo "hil: tc: controller's queue on vcan1 throttled, exit $? at $EPOCHREALTIME"
    wait "$ctl_pid"; echo "hil: hyqctl exit $?"
    tc -s qdisc show dev vcan1 | sed 's/^/hil: /'
    tc qdisc del dev vcan1 root
    ;;
  *) echo "hil: unknown scenario $name"; exit 2;;
esac
finish
