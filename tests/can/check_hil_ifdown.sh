#!/usr/bin/env bash
# HIL on vcan: an interface goes down mid-run (`ip link set vcan2 down` in the guest) under
# hyqctl, the real controller, trotting on valve-emu (IMU on vcan4; the boards' clock watchdog
# at 250 ms, the guest's stalls would trip 50 ms).
# The backend must notice (POLLERR / ENETDOWN on the SYNC), say it (a FAULT event naming the
# bus), go safe (NMT enter-preop and SAFE commands on the other buses; the boards on vcan2 go
# safe by their own watchdog, unreachable), and keep cycling without a crash or a busy loop
# (hyqctl's and the emulator's CPU while it is down). When vcan2 is back the robot stays safe
# (docs/can-bus.md section 6): an INFO event says so, an operator stop and start do not re-arm
# it (ctl stands, sees the joints in fault, goes safe again; start is refused), no torque
# command appears on any bus; a new hyqctl (hal_open: NMT reset and start of every node) trots
# again, vcan2's boards included.
set -u
. tests/can/hil_common.sh
for b in "$BIN/hyqctl" "$BIN/hyq-gait" "$HELPERS/hyq-lcm-probe"; do
  [[ -x $b ]] || { echo "FAIL: $b not built"; exit 1; }
done
hil_run ifdown; rc=$?
(( rc == 77 )) && exit 77
(( rc == 0 )) || { echo "FAIL: scenario exit $rc"; cat "$dir/ctl.out" "$dir/emu.out"; exit 1; }
failed=0
g() { sed -n "s|^hil: $1.* at \([0-9.]*\)$|\1|p" "$dir/guest.out" | head -n1; } # a time stamp
t_down=$(g "vcan2 down") t_up=$(g "vcan2 up") t_op=$(g "operator stop/start done") t_re=$(g "restart")
echo "note: down $t_down, up $t_up, operator $t_op, restart $t_re"
expect "vcan2 went down and came back" '[[ -n $t_down && -n $t_up && -n $t_re ]]'
expect "hyqctl survived (alive while down, exit 0 on SIGTERM)" \
  'grep -q "hyqctl alive after 2 s down" "$dir/guest.out" && grep -q "hyqctl exit 0 (SIGTERM)" "$dir/guest.out"'
expect "said as a FAULT naming the bus, then the safe state" \
  'grep -q "event 5: bus vcan2 down" "$dir/ctl.out" && grep -q "event 7: safe state: bus vcan2 down" "$dir/ctl.out"'
# (the error reaches the HAL as POLLERR, socket_errors, or on its next write, which takes it)
expect "the HAL counted the failed sends (hal stats)" \
  'grep -q "safe_latched 1" "$dir/ctl.out" && grep -Eq "tx_errors [1-9]" "$dir/ctl.out"'
# No busy loop: CPU per cycle (SYNCs on vcan0 in the log) while vcan2 was down against the 2 s
# before; a process spinning on the dead socket burns CPU without cycles.
read -r tck tb0 tb1 cb eb td0 td1 cd ed < <(sed -n 's/^hil: cpu: clk_tck \([0-9]*\) before \([0-9.]*\) \([0-9.]*\) hyqctl \([0-9-]*\) valve-emu \([0-9-]*\) down \([0-9.]*\) \([0-9.]*\) hyqctl \([0-9-]*\) valve-emu \([0-9-]*\)$/\1 \2 \3 \4 \5 \6 \7 \8 \9/p' "$dir/guest.out")
"$BIN/hyq-canmon" --dump -p 0 -I "$dir/bus.log" >"$dir/canmon.dump"
syncs() { awk -v a="$1" -v b="$2" '$2 == "vcan0" && $3 == "SYNC" && $1 >= a && $1 < b { n++ } END { print n + 0 }' "$dir/canmon.dump"; }
nb=$(syncs "${tb0:-0}" "${tb1:-0}") nd=$(syncs "${td0:-0}" "${td1:-0}")
echo "note: CPU before: hyqctl ${cb:-?}, valve-emu ${eb:-?} ticks of 1/${tck:-?} s in $nb cycles; while down: ${cd:-?}, ${ed:-?} in $nd cycles"
grep "^hil: ctx switches" "$dir/guest.out" | sed 's/^hil: /note: /'
# 5x: the guest's tick accounting charges the loopback's packet work to whoever runs (seen:
# 0.1 -> 0.4 ticks a cycle for the emulator with nothing spinning); a spin takes the CPU
# without cycles, far beyond that
expect "no busy loop: cycles went on while down, CPU per cycle within 5x of before (both processes)" \
  '(( nb > 0 && nd >= nb / 4 )) && awk -v cb="$cb" -v eb="$eb" -v cd="$cd" -v ed="$ed" -v nb="$nb" -v nd="$nd" "BEGIN { exit !(cd / nd <= 5 * (cb + 1) / nb && ed / nd <= 5 * (eb + 1) / nb) }"'
expect "up again said; the operator's start refused (safe: stop first)" \
  'grep -q "text=bus vcan2 up again; the safe state holds until reopened" "$dir/probe.out" && grep -q "hyq-gait start exit 1" "$dir/guest.out" && grep -q "now safe; stop first" "$dir/gait_start.out"'
expect "after the operator's stop, safe again at once (the joints are in fault or implausible)" \
  'awk "/text=stop: standing/ { s = 1 } s && /text=safe state: / { ok = 1 } END { exit !ok }" "$dir/probe.out"'
python3 - "$dir/canmon.dump" "$t_down" "$t_up" "$t_re" <<'PY' || failed=1
import sys
dump, t_down, t_up, t_re = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
nmt, torque_between, safe_hb, fault_hb, torque_after = {}, [], {}, set(), set()
last_vcan2 = None  # the last frame on vcan2 before the safe state: when it really went down
for line in open(dump):
    f = line.split()
    if len(f) < 4 or "." not in f[0]:
        continue
    t, bus, kind = float(f[0]), f[1], f[2]
    kv = dict(x.split("=", 1) for x in f[3:] if "=" in x)
    if bus == "vcan2" and t_down < t and not nmt:
        last_vcan2 = t
    if kind == "NMT" and kv["cmd"] == "0x80" and t > t_down and bus not in nmt:
        nmt[bus] = t
    elif kind == "CMD" and t_down < t < t_re and kv["mode"] != "0" and nmt:
        torque_between.append(line.strip())
    elif kind == "CMD" and t > t_re and kv["mode"] == "1":
        torque_after.add(int(kv["node"]))
    elif kind == "HB" and t_down < t < t_re:
        if kv["state"] in ("1", "3") and nmt and t > min(nmt.values()):
            safe_hb.setdefault(int(kv["node"]), kv["state"])
        if kv["state"] == "3" and t > t_up:
            fault_hb.add(int(kv["node"]))
bad = 0
first = min(nmt.values()) if nmt else None
# `ip link set down` takes 0.1-1 s in this guest; traffic goes on meanwhile
lat_ms = (first - last_vcan2) * 1e3 if first and last_vcan2 else -1
print(f"note: enter-preop on {sorted(nmt)} {((first - t_down) * 1e3) if first else -1:.1f} ms after"
      f" `ip link set vcan2 down` began, {lat_ms:.1f} ms after the last frame on vcan2")
if not 0 <= lat_ms <= 1000:  # hal_wait's 500 ms (wait_us) for a SYNC the kernel dropped, + slack
    print("FAIL: the safe state came more than 1 s after vcan2 went quiet")
    bad = 1
for bus in ("vcan0", "vcan1", "vcan3", "vcan4"):
    if bus not in nmt:
        print(f"FAIL: no enter-preop NMT on {bus} after the interface went down")
        bad = 1
if torque_between:
    print(f"FAIL: {len(torque_between)} torque commands after the safe state, first: {torque_between[0]}")
    bad = 1
others = [1, 2, 3, 4, 5, 6, 10, 11, 12]
if not set(others) <= set(safe_hb):
    print(f"FAIL: not every board of the other buses left OPERATIONAL: {sorted(safe_hb)}")
    bad = 1
else:  # pre-operational: the HAL's NMT; FAULT: its own watchdog was first (a stalled guest)
    print("note: the other buses' boards: "
          + ", ".join(f"{n} {'preop' if safe_hb[n] == '1' else 'fault'}" for n in others))
if not {7, 8, 9} <= fault_hb:
    print(f"FAIL: vcan2's boards did not say FAULT (their watchdog) once it was up: {sorted(fault_hb)}")
    bad = 1
if not set(range(1, 13)) <= torque_after:
    print(f"FAIL: after the restart, torque commands only to nodes {sorted(torque_after)}")
    bad = 1
if not bad:
    print("ok: other buses safe (enter-preop, SAFE commands), vcan2's boards safe by their watchdog,"
          " no torque until the restart, all 12 commanded again after it")
sys.exit(bad)
PY
expect "the restarted hyqctl trotted and stopped only at its --duration" \
  'grep -q "second hyqctl exit 0" "$dir/guest.out" && grep -c "event 7:" "$dir/ctl2.out" | grep -qx 1 && grep -q "duration 3 s reached" "$dir/ctl2.out" && grep -q "safe_latched 0" "$dir/ctl2.out"'
exit "$failed"
