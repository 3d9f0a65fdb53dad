# Sourced by the check_hil_*.sh scripts (host side): runs a scenario of hil_scenario.sh under
# tools/can/uml-run.sh and offers small graders. Needs O (default build); BIN = $O/bin.
O=${O:-build}
BIN=${BIN:-$O/bin}
export O BIN

hil_run() { # scenario -> sets $dir; returns the guest's status (77: skip)
  local name=$1
  dir=$O/can-hil/$name
  mkdir -p "$dir"
  for b in "$BIN/valve-emu" "$BIN/hyqctl" "$BIN/hyq-canmon" "$O/tests/helpers/hyq-canfault" \
    "$O/tests/helpers/hyq-lcm-probe"; do
    [[ -x $b ]] || { echo "FAIL: $b not built"; return 1; }
  done
  local rc=0
  tools/can/uml-run.sh -n 5 -t 240 -o "$dir/guest.out" -- \
    bash tests/can/hil_scenario.sh "$name" "$dir" || rc=$?
  (( rc == 77 )) && { cat "$dir/guest.out" 2>/dev/null; return 77; }
  cat "$dir/guest.out"
  grep -h "uml-run:" "$dir/guest.out.console" 2>/dev/null || true
  return "$rc"
}

# The controller's counters at exit, as hyqctl (and hyq-canfault) print them on stderr:
#   PROG: N ticks (S stale), ...                      the loop's
#   PROG: hal socketcan: cycles N, missed_cycles M, ... the backend's, name value pairs
# hal_val NAME [FILE]: the backend's counter NAME (FILE: $dir/ctl.out)
hal_val() {
  sed -n 's/^[a-z-]*: hal socketcan: //p' "${2:-$dir/ctl.out}" | tail -n1 | tr ',' '\n' |
    sed -n "s/^ *$1 \([0-9-]*\)\$/\1/p"
}
# ticks [FILE]: the loop's ticks; stale_ticks [FILE]: those on the last state (a lost stream)
ticks() { sed -n 's/^[a-z-]*: \([0-9]*\) ticks (\([0-9]*\) stale).*/\1/p' "${1:-$dir/ctl.out}" | tail -n1; }
stale_ticks() { sed -n 's/^[a-z-]*: \([0-9]*\) ticks (\([0-9]*\) stale).*/\2/p' "${1:-$dir/ctl.out}" | tail -n1; }
# probe_val LINE KEY [FILE]: KEY=value of hyq-lcm-probe's summary line LINE (bus_stats,
# last_state, status, ...; FILE: $dir/probe.out)
probe_val() { grep "^$1 " "${3:-$dir/probe.out}" | tail -n1 | tr ' ' '\n' | sed -n "s/^$2=//p"; }
# the backend's events heard on LCM (hyq-lcm-probe): probe_events KIND TEXT [FILE] counts them
probe_events() { grep -c "^event kind=$1 .*text=$2" "${3:-$dir/probe.out}"; }
# The backend's own safe-state event (its reasons: a bus, a node, the IMU), as hyqctl prints it;
# ctl's own safe states and the exit's are other events 7.
hal_safe_events() { grep -E "event 7: safe state: (bus |node |IMU )" "${1:-$dir/ctl.out}"; }

expect() { # description, shell test
  if eval "$2"; then echo "ok: $1"; else echo "FAIL: $1 ($2)"; failed=1; fi
}
