#!/usr/bin/env bash
# Guest side of the HIL checks: runs one scenario on vcan0..3 (+ vcan4: IMU, lockstep only) (inside User-mode Linux or on a
# kernel with vcan; tools/can/uml-run.sh provides the interfaces). Writes into OUTDIR:
#   bus.log   candump -L of all buses     emu.out  valve-emu stdout+stderr
#   hal.out   hyq-canhal stdout+stderr         the check scripts grade these on the host.
#   hil_scenario.sh lockstep|watchdog|lostnode|flood|busoff OUTDIR
# flood replays OUTDIR/flood.log (tests/can/flood_gen.py; check_hil_flood.sh writes it).
set -u
name=$1 outdir=$2
BIN=${BIN:-${O:-build}/bin}
HELPERS=${O:-build}/tests/helpers # hyq-canhal: a test helper
buses=vcan0,vcan1,vcan2,vcan3
url="socketcan://$buses?pace=0"
imu=()
if [[ $name == lockstep ]]; then # the IMU board on its own bus, vcan4
  url="socketcan://$buses?pace=0&imu=vcan4"
  imu=(--imu vcan4)
fi
mkdir -p "$outdir"
rm -f "$outdir"/bus.log "$outdir"/emu.out "$outdir"/hal.out

for b in "$BIN/valve-emu" "$HELPERS/hyq-canhal" "$(command -v candump)"; do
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
finish() { # waits for the emulator (idle exit), stops candump
  wait "$emu_pid"; emu_rc=$?
  sleep 0.2
  kill -INT "$dump_pid" 2>/dev/null; wait "$dump_pid" 2>/dev/null
  echo "hil: valve-emu exit $emu_rc"
  # the recorder's own losses (kernel drops): the log checks cannot hold then, say why
  grep -h "dropped by the kernel" "$outdir/candump.err" 2>/dev/null | sed 's/^/hil: recorder: /' 
  return "$emu_rc"
}

start_candump
# Lockstep runs on simulated time; wall-clock limits are generous because a busy host stalls
# the guest for 100+ ms (measured). The watchdog scenario uses 250 ms.
case $name in
  watchdog) start_emu --wd-ms 250 --gather-ms 1000;;
  lostnode) start_emu --wd-ms 5000 --gather-ms 1000 --mute 4@1000;;
  *) start_emu --wd-ms 5000 --gather-ms 1000;;
esac
sleep 0.3 # both sockets bound before the first NMT
case $name in
  lockstep)
    "$HELPERS/hyq-canhal" --cycles "${HIL_CYCLES:-3000}" --timeout-us 2000000 --nan-at 1500 "$url" >"$outdir/hal.out" 2>&1
    echo "hil: hyq-canhal exit $?"
    ;;
  watchdog)
    "$HELPERS/hyq-canhal" --cycles 1000000000 "$url" >"$outdir/hal.out" 2>&1 &
    hal_pid=$!
    sleep 1.5
    kill -KILL "$hal_pid"; wait "$hal_pid" 2>/dev/null
    echo "hil: hyq-canhal killed (SIGKILL) after 1.5 s"
    ;;
  lostnode)
    "$HELPERS/hyq-canhal" --cycles 2000 --timeout-us 200000 "$url" >"$outdir/hal.out" 2>&1
    echo "hil: hyq-canhal exit $?"
    ;;
  flood)
    "$HELPERS/hyq-canhal" --cycles 3000 --timeout-us 2000000 "$url" >"$outdir/hal.out" 2>&1 &
    hal_pid=$!
    sleep 0.3
    # the junk of tests/can/flood_gen.py (written by check_hil_flood.sh), at its own pace:
    # random ids, lengths and data on vcan0 (no valid NMT/SYNC, no valid fault report of a
    # node on its own bus), node 2's state id on its bus, node 1's state id on vcan2
    canplayer -I "$outdir/flood.log" &
    g1=$!
    wait "$hal_pid"; echo "hil: hyq-canhal exit $?"
    wait "$g1"; echo "hil: canplayer exit $?"
    ;;
  busoff)
    "$HELPERS/hyq-canhal" --cycles 1500 --timeout-us 2000000 "$url" >"$outdir/hal.out" 2>&1 &
    hal_pid=$!
    sleep 2
    # what a controller's driver reports on bus-off (CAN_ERR_FLAG | CAN_ERR_BUSOFF), injected
    cansend vcan1 20000040#0000000000000000; echo "hil: cansend bus-off exit $?"
    wait "$hal_pid"; echo "hil: hyq-canhal exit $?"
    ;;
  *) echo "hil: unknown scenario $name"; exit 2;;
esac
finish
