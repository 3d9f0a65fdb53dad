#!/usr/bin/env bash
# HIL on vcan: the controller (hyqctl, standing) is killed with SIGKILL mid-run, so nothing
# says goodbye. Every emulated board must take its valve safe by itself within its watchdog
# (250 ms here: the busy host stalls the guest for 100+ ms, which must not trip it early): an EMCY 0x8250 and a FAULT heartbeat from all 12 nodes in the candump log,
# the board's own figure (EMCY detail, ms since the last valid command) within 250 + 20 ms,
# and the log's time from each node's last command to its EMCY within 250 ms + 150 ms UML slack.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/hil_lib.sh"
hil_guest() {
  start_candump
  # the boards' watchdog at 250 ms: a busy host stalls the guest for 100+ ms (measured)
  start_emu --wd-ms 250 --gather-ms 1000
  sleep 0.3 # both sockets bound before the first NMT
  "${hyqctl[@]}" --hal "$(hil_url 200000)" >"$outdir/ctl.out" 2>&1 &
  local ctl_pid=$!
  sleep 1.5
  kill -KILL "$ctl_pid"; wait "$ctl_pid" 2>/dev/null
  echo "hil: hyqctl killed (SIGKILL) after 1.5 s"
  finish
}
hil_scenario watchdog "$@"
hil_run; rc=$?
(( rc == 77 )) && exit 77 # uml-run said SKIP: why
(( rc == 0 )) || { cat "$dir/emu.out"; fail "scenario exit $rc"; }
failed=0
"$BIN/hyq-canmon" --dump -p 0 -I "$dir/bus.log" >"$dir/canmon.dump"
tail -n1 "$dir/canmon.dump"
expect "all 12 boards end in fault" \
  '[[ $(emu_states) == "fault fault fault fault fault fault fault fault fault fault fault fault" ]]'
python3 - "$dir/canmon.dump" <<'PY' || failed=1
import re, sys
last_cmd, emcy, hb_fault = {}, {}, {}
for line in open(sys.argv[1]):
    f = line.split()
    if len(f) < 3 or not re.match(r"^\d+\.\d+$", f[0]):
        continue
    kv = dict(x.split("=", 1) for x in f[3:] if "=" in x)
    t = float(f[0])
    if f[2] == "CMD":
        last_cmd[int(kv["node"])] = t
    elif f[2] == "EMCY" and kv["code"] == "0x8250" and int(kv["node"]) not in emcy:
        emcy[int(kv["node"])] = (t, int(kv["detail"]))
    elif f[2] == "HB" and kv["state"] == "3":
        hb_fault.setdefault(int(kv["node"]), t)
bad = 0
worst = 0.0
for n in range(1, 13):
    if n not in last_cmd or n not in emcy or n not in hb_fault:
        print(f"FAIL: node {n}: last cmd {last_cmd.get(n)}, EMCY {emcy.get(n)}, FAULT hb {hb_fault.get(n)}")
        bad += 1
        continue
    dt = emcy[n][0] - last_cmd[n]
    worst = max(worst, dt)
    if dt < 0:
        print(f"FAIL: node {n}: tripped {-dt * 1e3:.0f} ms before the controller's last command"
              " (a stall while it was alive?)")
        bad += 1
    elif not (0.25 - 0.01 <= dt <= 0.25 + 0.15) or not (250 <= emcy[n][1] <= 270):
        print(f"FAIL: node {n}: EMCY {dt * 1e3:.1f} ms after its last command, board says {emcy[n][1]} ms")
        bad += 1
print(f"watchdog: 12 boards safe, EMCY at most {worst * 1e3:.1f} ms after the last command"
      f" (board figures {sorted(set(d for _, d in emcy.values()))} ms)" if not bad else f"{bad} nodes failed")
sys.exit(1 if bad else 0)
PY
(( failed == 0 )) && echo "ok: every valve safe within the watchdog after the controller died"
exit "$failed"
