# The HIL checks' plumbing (sourced by tests/can/check_hil_*.sh after tests/lib/check.sh). Each
# check is one scenario, whole: its guest side (hil_guest: what runs on vcan0..4 inside
# User-mode Linux, or on a kernel with vcan) and its grading (the rest of the script). The check
# runs itself in the guest:
#
#   hil_guest() { start_candump; start_emu OPTIONS; ...programs...; finish; }
#   hil_scenario NAME "$@"  # in the guest (the script run with --hil-guest): hil_guest, exit;
#                           # on the host: sets dir ($O/can-hil/NAME) and goes on
#   hil_run [TIMEOUT_S]     # boots tools/can/uml-run.sh -n 5 running this script with
#                           # --hil-guest; the guest's status (77: skip); prints guest.out
#
# The controller is hyqctl itself, as a user runs it ("${hyqctl[@]}" --hal "$(hil_url WAIT_US)"
# ...: ctl idle, its stand, unless --autostart; --cycles N: N ticks on a new state, the
# lockstep's simulated time), except where a controller fault is the point: hyq-canfault
# (hyqctl's loop with the fault in the HAL's write; a check that runs it adds it to hil_progs).
# The IMU board is on vcan4 in every scenario (valve-emu --imu vcan4, imu=vcan4 in the URL):
# with the legs moving and the IMU reading the same identity forever, ctl would rightly take the
# IMU for frozen and go safe (plaus_). Before hil_scenario a check may set hil_progs (the
# programs it needs; default valve-emu hyqctl hyq-canmon hyq-lcm-probe). In the guest, outdir
# is where the programs write (default $dir; sub_case CASE: $dir/CASE until end_case):
#   bus.log    every bus (hyq-canrec, candump -L format; HIL_CANDUMP=1: candump itself)
#   emu.out    valve-emu's stdout+stderr
#   ctl.out    hyqctl's stderr (its events; at exit its counters and its "hyqctl: result" line)
#   probe.out  hyq-lcm-probe on the guest's LCM (start_probe): events, bus statistics, the last
#              echoed state
#   hal.out    hyq-canfault's stderr (the same, its line "hyq-canfault: result")
# the check's own programs write beside them. What the guest says for the grading: "hil:
# KEY=VALUE" lines (guest_val KEY on the host).
# shellcheck shell=bash
buses=vcan0,vcan1,vcan2,vcan3
hil_progs=${hil_progs:-valve-emu hyqctl hyq-canmon hyq-lcm-probe} # what the scenario runs (built: $BIN, $HELPERS)
hil_guest_mode=0
lcm="udpm://239.255.76.67:7667?ttl=0" # the guest's: hyqctl's and the backend's default
imu=(--imu vcan4)
# hyqctl on the bus: the user's program, as a user runs it (--no-rt: the guest has one CPU). An
# array, not a function: a function in the background would be a subshell, and $! its pid.
hyqctl=("$BIN/hyqctl" --no-rt)
# hil_url WAIT_US: the HAL URL; lockstep with the emulator (pace=0), hal_wait's timeout at least
# WAIT_US (a loaded guest answers in 1-10 ms, later than a 1 kHz controller's own timeout)
hil_url() { echo "socketcan://$buses?pace=0&wait_us=$1&imu=vcan4"; }

hil_scenario() {
  local name=$1; shift
  dir=$O/can-hil/$name
  [[ ${1:-} == --hil-guest ]] || return 0
  hil_guest_mode=1
  # the guest halts when this exits: no waiting at exit for what a scenario left running
  trap 'rm -rf "$tmp"' EXIT
  outdir=$dir
  mkdir -p "$outdir"
  rm -f "$outdir"/bus.log "$outdir"/emu.out "$outdir"/ctl.out "$outdir"/hal.out "$outdir"/probe.out
  local p
  for p in $hil_progs; do
    [[ -x $BIN/$p || -x $HELPERS/$p ]] || { echo "hil: missing $p"; exit 1; }
  done
  command -v candump >/dev/null || { echo "hil: missing candump (can-utils)"; exit 1; }
  hil_guest
  exit $?
}

hil_run() { # [timeout s, default 240] -> the guest's status (77: skip)
  local tmo=${1:-240}
  mkdir -p "$dir"
  local p
  for p in $hil_progs; do
    [[ -x $BIN/$p || -x $HELPERS/$p ]] || { echo "FAIL: $p not built ($BIN, $HELPERS)"; return 1; }
  done
  local rc=0
  tools/can/uml-run.sh -n 5 -t "$tmo" -o "$dir/guest.out" -- bash "$0" --hil-guest || rc=$?
  (( rc == 77 )) && { cat "$dir/guest.out" 2>/dev/null; return 77; }
  cat "$dir/guest.out"
  grep -h "uml-run:" "$dir/guest.out.console" 2>/dev/null || true
  return "$rc"
}

# ---- the guest's side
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
  echo "hil: valve_emu_exit=$emu_rc"
  # the recorder's own losses (kernel drops): the log checks cannot hold then, say why
  grep -h "dropped by the kernel" "$outdir/candump.err" 2>/dev/null | sed 's/^/hil: recorder: /'
  return "$emu_rc"
}

start_probe() { # SECONDS: what hyqctl and the backend say on LCM (stopped by stop_probe)
  "$HELPERS/hyq-lcm-probe" --lcm "$lcm" --duration "$1" >"$outdir/probe.out" 2>&1 &
  probe_pid=$!
}
stop_probe() {
  sleep 0.2 # the last messages (the exit's event, the echoed safe command)
  kill -TERM "$probe_pid" 2>/dev/null; wait "$probe_pid"
}
# sub_case CASE: $outdir/CASE/ for what follows, emptied (back with end_case)
sub_case() {
  hil_base=$outdir outdir=$outdir/$1
  mkdir -p "$outdir"
  rm -f "$outdir"/bus.log "$outdir"/emu.out "$outdir"/ctl.out "$outdir"/hal.out "$outdir"/probe.out
}
end_case() { outdir=$hil_base; }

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

# ---- the host's side: the bus log
# no_torque_after_nmt DUMP: after the first enter-preop NMT, every command is SAFE (mode 0).
no_torque_after_nmt() {
  ! awk '/ NMT cmd=0x80 /{p=1} p && / CMD / && !/ mode=0 /{bad=1} END{exit !bad}' "$1"
}
# ctl_result FILE KEY: KEY of the controller's result line at exit, "hyqctl: result KEY=VALUE
# ..." (hyqctl --help) or hyq-canfault's "hyq-canfault: result ...": stop, safe, ticks,
# stale_ticks, hal_write_errors, ..., the backend's typed counters as hal.NAME (hal.states_read,
# hal.cmds_refused, ...), its own as hal.socketcan.NAME
ctl_result() { kv "$1" "$2" '\(hyqctl\|hyq-canfault\): result'; }
# sc_val NAME [FILE]: the socketcan backend's own counter NAME (hal.socketcan.NAME: cycles,
# missed_cycles, safe_latched, lost_mask, tx_errors, ...) on FILE's result line ($dir/ctl.out)
sc_val() { ctl_result "${2:-$dir/ctl.out}" "hal.socketcan.$1"; }
# probe_val LINE KEY [FILE]: KEY=value of hyq-lcm-probe's summary line LINE (bus_stats,
# last_state, status, ...; FILE: $dir/probe.out)
probe_val() { kv "${3:-$dir/probe.out}" "$2" "$1"; }
# probe_events KIND TEXT [FILE]: how many events of KIND whose text starts with TEXT were heard
# on LCM (hyq-lcm-probe's "event kind=K ... text=..." lines; FILE: $dir/probe.out)
probe_events() { grep -c "^event kind=$1 .*text=$2" "${3:-$dir/probe.out}"; }
# hal_safe_events [FILE]: the backend's own safe-state events (its reasons: a bus, a node, the
# IMU) as hyqctl prints them (FILE: $dir/ctl.out); ctl's own safe states and the exit's are
# other events 7
hal_safe_events() { grep -E "event 7: safe state: (bus |node |IMU )" "${1:-$dir/ctl.out}"; }
# guest_val KEY: the value of the guest's last "hil: KEY=VALUE" line (guest.out)
guest_val() { sed -n "s/^hil: $1=//p" "$dir/guest.out" | tail -n 1; }
# emu_val [DIR] KEY: a counter of valve-emu's summary line ("valve-emu: cycles N partial N ...",
# name value pairs) in DIR/emu.out (default $dir)
emu_val() {
  local d=$dir; [[ $# -ge 2 ]] && { d=$1; shift; }
  sed -n 's/^valve-emu: cycles /cycles /p' "$d/emu.out" | tail -n 1 |
    awk -v k="$1" '{for (i = 1; i < NF; i += 2) if ($i == k) print $(i + 1)}'
}
# emu_states [DIR]: the 12 joint boards' final states, space-separated ("valve-emu: node
# states ..."); emu_imu_state [DIR]: the IMU board's (the 13th)
emu_states() { sed -n 's/^valve-emu: node states //p' "${1:-$dir}/emu.out" | tail -n 1 | cut -d' ' -f1-12; }
emu_imu_state() { sed -n 's/^valve-emu: node states //p' "${1:-$dir}/emu.out" | tail -n 1 | cut -d' ' -f13; }
# canmon_dropped DUMP: hyq-canmon's count of undecodable frames (its last line: "dropped:
# unknown N bad_len N bad_value N"), the sum; empty if the line is missing
canmon_dropped() {
  tail -n 1 "$1" | awk '/dropped: / {for (i = 1; i < NF; i++) if ($i == "unknown" || $i == "bad_len" || $i == "bad_value") { s += $(i + 1); n++ } } END { if (n == 3) print s }'
}
