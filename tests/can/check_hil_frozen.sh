#!/usr/bin/env bash
# HIL on vcan, issue 13 probe 10: a valve board answering frozen values with valid seq and
# status. hyqctl (the real controller) trots on valve-emu over the bus (IMU on vcan4); joint 4's
# board (rf_hfe, node 5 on vcan1) freezes after cycle 600 (valve-emu --freeze 4@600: q as it
# was, qd 0, tau as it was) and stays frozen. The controller must flag it (plaus_: "joint
# values frozen", its commands moving meanwhile) and go safe, the SAFE_STATE event naming the
# joint, on stderr and on LCM; from the bus log: the frozen state frames were accepted (seq
# right, no seq error), and the first SAFE command to node 5 answers the 50th frozen sample
# (plaus.stuck_ticks = 50), no torque command after it.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/hil_lib.sh"
hil_guest() {
  start_candump
  # joint 4 (rf_hfe) freezes 600 cycles into the run (0.6 s of trot: a step of the 1.7 Hz gait)
  start_emu --wd-ms 5000 --gather-ms 1000 --freeze 4@600
  sleep 0.3 # both sockets bound before the first NMT
  local ctl_pid k
  start_probe 60
  sleep 0.2
  # trotting from the start; the board freezes at cycle 600 and stays frozen. The run ends
  # 1 s after the first safe state (or after 60 s: the guest cycles at 1-12 ms here). ctl.out
  # emptied first: the loop polls it before the background hyqctl may have truncated it, and
  # the last run's "event 7:" ended the run at once (2 of 3 reruns failed so).
  : >"$outdir/ctl.out"
  "${hyqctl[@]}" --hal "$(hil_url 500000)" --autostart --duration 60 >"$outdir/ctl.out" 2>&1 &
  ctl_pid=$!
  for ((k = 0; k < 600; k++)); do
    grep -q "event 7:" "$outdir/ctl.out" 2>/dev/null && break
    sleep 0.1
  done
  sleep 1
  kill -TERM "$ctl_pid"; wait "$ctl_pid"; echo "hil: ctl_sigterm_exit=$?"
  kill -TERM "$probe_pid"; wait "$probe_pid"
  finish
}
hil_scenario frozen "$@"
need hyqctl hyq-lcm-probe
hil_run; rc=$?
(( rc == 77 )) && exit 77 # uml-run said SKIP: why
(( rc == 0 )) || { cat "$dir/ctl.out" "$dir/emu.out"; fail "scenario exit $rc"; }
failed=0
expect "the board froze" 'grep -q "joint 4 (rf_hfe) frozen after cycle 600" "$dir/emu.out"'
expect "flagged: the safe state names the frozen joint (stderr)" \
  '[[ $(grep -m1 "event 7:" "$dir/ctl.out") == *"safe state: implausible state: joint values frozen (rf_hfe)"* ]]'
expect "and on LCM (HYQ_EVENT, kind SAFE_STATE)" \
  'grep -q "event kind=7 .*text=safe state: implausible state: joint values frozen (rf_hfe)" "$dir/probe.out"'
expect "the frozen frames were valid (no seq error, no drop at the HAL)" \
  '[[ $(sc_val seq_errors) == 0 && $(ctl_result "$dir/ctl.out" hal.malformed) == 0 && $(ctl_result "$dir/ctl.out" hal.states_dropped) == 0 ]]'
"$BIN/hyq-canmon" --dump -p 0 -I "$dir/bus.log" >"$dir/canmon.dump"
python3 - "$dir/canmon.dump" <<'PY' || failed=1
import sys
states, safe_at, torque_after, syncs = [], None, 0, 0
for line in open(sys.argv[1]):
    f = line.split()
    if len(f) < 4 or "." not in f[0]:
        continue
    kv = dict(x.split("=", 1) for x in f[3:] if "=" in x)
    if f[2] == "SYNC" and f[1] == "vcan1":
        syncs += 1
    elif f[2] == "STATE" and kv.get("node") == "5":
        states.append((kv["q_rad"], kv["qd_rad_s"], kv["tau_nm"], syncs, float(f[0])))
    elif f[2] == "CMD" and kv.get("node") == "5":
        if safe_at is None and kv["mode"] == "0" and len(states) > 10:
            safe_at = (syncs, float(f[0]))
        elif safe_at is not None and kv["mode"] != "0":
            torque_after += 1
# the frozen run: the longest run of identical (q, qd, tau) frames
best, start = (0, 0), 0
for i in range(1, len(states) + 1):
    if i == len(states) or states[i][:3] != states[start][:3]:
        if i - start > best[1] - best[0]:
            best = (start, i)
        start = i
i0, i1 = best
q, qd, tau = states[i0][:3]
print(f"note: node 5 answered q {q} rad, qd {qd}, tau {tau} for {i1 - i0} frames in a row")
bad = 0
if safe_at is None:
    print("FAIL: no SAFE command to node 5")
    sys.exit(1)
# samples of the frozen run up to and including the one the first SAFE command answers
n = sum(1 for s in states[i0:i1] if s[3] <= safe_at[0])
dt_ms = (safe_at[1] - states[i0][4]) * 1e3
print(f"note: the first SAFE command to node 5 answers frozen sample {n}, {dt_ms:.1f} ms of wall time"
      f" ({n} ms of the robot's 1 kHz cycle) after the first frozen frame")
if not 49 <= n <= 51:
    print("FAIL: want the 50th frozen sample (plaus.stuck_ticks 50)")
    bad = 1
if qd != "0.000":
    print("FAIL: the frozen velocity is not 0")
    bad = 1
if torque_after:
    print(f"FAIL: {torque_after} torque commands to node 5 after the first SAFE one")
    bad = 1
sys.exit(bad)
PY
exit "$failed"
