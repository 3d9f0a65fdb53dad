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
# Before hil_scenario a check may set hil_imu=1 (the IMU board on vcan4: valve-emu --imu vcan4,
# imu=vcan4 in $url) and hil_progs (the programs it needs; default valve-emu hyq-canhal
# hyq-canmon). In the guest, outdir is where the programs write (default $dir):
#   bus.log  every bus (hyq-canrec, candump -L format; HIL_CANDUMP=1: candump itself)
#   emu.out  valve-emu's stdout+stderr; the check's own programs write beside them.
# What the guest says for the grading: "hil: KEY=VALUE" lines (guest_val KEY on the host).
# shellcheck shell=bash
buses=vcan0,vcan1,vcan2,vcan3
hil_imu=${hil_imu:-0}
hil_progs=${hil_progs:-valve-emu hyq-canhal hyq-canmon} # what the scenario runs (built: $BIN, $HELPERS)
hil_guest_mode=0

hil_scenario() {
  local name=$1; shift
  dir=$O/can-hil/$name
  url="socketcan://$buses?pace=0"
  imu=()
  if (( hil_imu )); then # the IMU board, vcan4
    url="socketcan://$buses?pace=0&imu=vcan4"
    imu=(--imu vcan4)
  fi
  [[ ${1:-} == --hil-guest ]] || return 0
  hil_guest_mode=1
  # the guest halts when this exits: no waiting at exit for what a scenario left running
  trap 'rm -rf "$tmp"' EXIT
  outdir=$dir
  mkdir -p "$outdir"
  rm -f "$outdir"/bus.log "$outdir"/emu.out "$outdir"/hal.out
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

# key=value from the last line of hal.out (hyq-canhal's summary)
hal_val() { kv "$dir/hal.out" "$1"; }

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
# ctl_result FILE KEY: KEY of hyqctl's "hyqctl: result KEY=VALUE ..." line at exit (its --help;
# the socketcan backend's counters as hal.NAME)
ctl_result() { kv "$1" "$2" "hyqctl: result"; }
# guest_val KEY: the value of the guest's last "hil: KEY=VALUE" line (guest.out)
guest_val() { sed -n "s/^hil: $1=//p" "$dir/guest.out" | tail -n 1; }
# emu_val [DIR] KEY: a counter of valve-emu's summary line ("valve-emu: cycles N partial N ...",
# name value pairs) in DIR/emu.out (default $dir)
emu_val() {
  local d=$dir; [[ $# -ge 2 ]] && { d=$1; shift; }
  sed -n 's/^valve-emu: cycles /cycles /p' "$d/emu.out" | tail -n 1 |
    awk -v k="$1" '{for (i = 1; i < NF; i += 2) if ($i == k) print $(i + 1)}'
}
# emu_states [DIR]: the boards' final states, space-separated ("valve-emu: node states ...")
emu_states() { sed -n 's/^valve-emu: node states //p' "${1:-$dir}/emu.out" | tail -n 1; }
# canmon_dropped DUMP: hyq-canmon's count of undecodable frames (its last line: "dropped:
# unknown N bad_len N bad_value N"), the sum; empty if the line is missing
canmon_dropped() {
  tail -n 1 "$1" | awk '/dropped: / {for (i = 1; i < NF; i++) if ($i == "unknown" || $i == "bad_len" || $i == "bad_value") { s += $(i + 1); n++ } } END { if (n == 3) print s }'
}
