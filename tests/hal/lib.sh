# Helpers for the closed-loop checks (sourced). Run from the top of the tree with O, BIN, RUN
# set (tools/run-checks.sh); BIN defaults to $O/bin, O to build.
set -u
O=${O:-build}
BIN=${BIN:-$O/bin}
HELPERS=${HELPERS:-$O/tests/helpers} # programs only the tests run
RUN=${RUN:-}
name=$(basename "$0" .sh)
tmp=$(mktemp -d "/tmp/hyq-$name.XXXXXX")
pids=()
cleanup() {
  local p
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
  wait 2>/dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT

# hyqctl config for the checks that are not about a lost stream: this machine (2 vCPU VM) pauses
# SCHED_OTHER processes for 100 ms now and then under load (CFS bandwidth throttling, measured),
# while a SCHED_FIFO hyqctl runs on; with the default 50 ms the fake robot or hyq-sim pausing
# would rightly count as a lost stream and end the trot. Also exercises --config.
conf=$tmp/hyqctl-test.conf
printf '# integration checks: survive 100 ms pauses of the state source\nsafety.stale_timeout_s = 0.5\n' >"$conf"

fail() {
  echo "FAIL: $*"
  local f
  for f in "$tmp"/*.log; do [[ -f $f ]] && { echo "---- $(basename "$f")"; tail -n 30 "$f"; }; done
  exit 1
}
skip() { echo "SKIP: $*"; exit 77; }

# need PROGRAM...: each must be built, in $BIN (user programs) or $HELPERS (test helpers).
need() {
  local p
  for p in "$@"; do [[ -x $BIN/$p || -x $HELPERS/$p ]] || fail "$p is not built ($BIN, $HELPERS)"; done
}

# A multicast URL of this run only: ttl=0 keeps it on the host, the port keeps other runs (and
# anyone on the default port 7667) out of it.
pick_url() {
  local port=$(( 20000 + (RANDOM * 32768 + RANDOM + $$) % 40000 ))
  echo "udpm://239.255.76.67:$port?ttl=0"
}

# need_udpm URL: skip if this machine cannot open LCM multicast (a network namespace without a
# multicast route: `ip route add 224.0.0.0/4 dev lo` fixes it).
need_udpm() {
  $RUN "$HELPERS/hyq-lcm-probe" --lcm "$1" --duration 0.01 >"$tmp/udpm.log" 2>&1 ||
    skip "LCM cannot open $1 here (no multicast route?): $(head -n 1 "$tmp/udpm.log")"
}

# wait_grep FILE PATTERN SECONDS: until PATTERN appears in FILE (0) or the time is up (1).
wait_grep() {
  local i
  for (( i = 0; i < $3 * 20; i++ )); do
    grep -q -- "$2" "$1" 2>/dev/null && return 0
    sleep 0.05
  done
  return 1
}

# field LINE-PREFIX KEY FILE: the value of KEY=... on the last line starting with LINE-PREFIX.
field() {
  grep "^$1 " "$3" | tail -n 1 | tr ' ' '\n' | sed -n "s/^$2=//p"
}

# Starts the probe (fake lockstep robot with --feed) and hyqctl on $url; waits until the
# controller's start event is on LCM (in $EVENT_LOG if set, else the probe's log). Sets probe
# and ctl pids. Extra hyqctl args: "$@".
start_loop() {
  $RUN "$HELPERS/hyq-lcm-probe" --lcm "$url" --feed --duration 60 ${PROBE_ARGS:-} \
    >"$tmp/probe.log" 2>&1 &
  probe=$!; pids+=("$probe")
  wait_grep "$tmp/probe.log" "^listening" 10 || fail "hyq-lcm-probe did not start"
  $RUN "$BIN/hyqctl" --hal "sim://$url" "$@" >"$tmp/hyqctl.log" 2>&1 &
  ctl=$!; pids+=("$ctl")
  wait_grep "${EVENT_LOG:-$tmp/probe.log}" "^event kind=8 " 10 ||
    fail "no GAIT_CHANGED event from hyqctl --autostart"
}

# stop SIGNAL PID: signal it and wait; its exit status in $rc (not in a subshell: only this
# shell can wait for its children).
stop() {
  kill "-$1" "$2" 2>/dev/null
  rc=0
  wait "$2" || rc=$?
}
