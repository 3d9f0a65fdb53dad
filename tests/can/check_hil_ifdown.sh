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
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/hil_lib.sh"
hil_guest() {
  start_candump
  # vcan2 goes down: the emulator stops waiting for its SYNC once its socket says so (as the
  # boards of the other buses would not wait on a real robot). The boards' clock watchdog at
  # 250 ms as in the watchdog scenario: this guest stalls for 50+ ms at times (seen: the
  # boards of the bus last written tripped at 50 ms before anything was injected).
  start_emu --wd-ms 250 --gather-ms 1000
  sleep 0.3 # both sockets bound before the first NMT
  local ctl_url ctl_pid cp ep tp c0 e0 t0 cv0 ci0 ev0 ei0 c1 e1 t1 cv1 ci1 ev1 ei1
  ctl_url=$(hil_url 500000)
  "${hyqctl[@]}" --hal "$ctl_url" --autostart --duration 30 >"$outdir/ctl.out" 2>&1 &
  ctl_pid=$!
  start_probe 40
  sleep 1 # trotting
  cpu_ticks "$ctl_pid"; cp=$ticks; cpu_ticks "$emu_pid"; ep=$ticks; tp=$EPOCHREALTIME
  sleep 2
  cpu_ticks "$ctl_pid"; c0=$ticks; cpu_ticks "$emu_pid"; e0=$ticks; t0=$EPOCHREALTIME
  ctx_sw "$ctl_pid"; cv0=$vcs ci0=$ics; ctx_sw "$emu_pid"; ev0=$vcs ei0=$ics
  ip link set vcan2 down; echo "hil: ip_down_exit=$?"
  echo "hil: t_down=$t0"
  echo "hil: ip link set down returned at $EPOCHREALTIME"
  sleep 2
  cpu_ticks "$ctl_pid"; c1=$ticks; cpu_ticks "$emu_pid"; e1=$ticks; t1=$EPOCHREALTIME
  ctx_sw "$ctl_pid"; cv1=$vcs ci1=$ics; ctx_sw "$emu_pid"; ev1=$vcs ei1=$ics
  echo "hil: ctx switches while down: hyqctl voluntary $((cv1 - cv0)) involuntary $((ci1 - ci0)) valve-emu voluntary $((ev1 - ev0)) involuntary $((ei1 - ei0))"
  # CPU ticks (1/CLK_TCK s) in the 2 s before and the 2 s while it is down, with the windows'
  # times: the check divides by the cycles the log shows in each (a busy loop burns CPU
  # without cycles)
  echo "hil: clk_tck=$(getconf CLK_TCK)"
  echo "hil: before_t0=$tp"; echo "hil: before_t1=$t0"
  echo "hil: before_ctl_ticks=$((c0 - cp))"; echo "hil: before_emu_ticks=$((e0 - ep))"
  echo "hil: down_t0=$t0"; echo "hil: down_t1=$t1"
  echo "hil: down_ctl_ticks=$((c1 - c0))"; echo "hil: down_emu_ticks=$((e1 - e0))"
  kill -0 "$ctl_pid" 2>/dev/null && echo "hil: ctl_alive_after_down=1"
  ip link set vcan2 up; echo "hil: ip_up_exit=$?"
  echo "hil: t_up=$EPOCHREALTIME"
  sleep 1
  # the operator: stop, then start (the way out of ctl's own safe state)
  "$BIN/hyq-gait" stop --wait >"$outdir/gait_stop.out" 2>&1; echo "hil: gait_stop_exit=$?"
  sleep 0.5
  "$BIN/hyq-gait" start --wait >"$outdir/gait_start.out" 2>&1; echo "hil: gait_start_exit=$?"
  echo "hil: t_operator=$EPOCHREALTIME"
  sleep 1
  kill -TERM "$ctl_pid"; wait "$ctl_pid"; echo "hil: ctl_sigterm_exit=$?"
  # the documented way out: a new hyqctl (hal_open resets and starts every node)
  echo "hil: t_restart=$EPOCHREALTIME"
  "${hyqctl[@]}" --hal "$ctl_url" --autostart --duration 3 >"$outdir/ctl2.out" 2>&1
  echo "hil: ctl2_exit=$?"
  kill -TERM "$probe_pid"; wait "$probe_pid"
  finish
}
hil_scenario ifdown "$@"
need hyqctl hyq-gait hyq-lcm-probe
hil_run; rc=$?
(( rc == 77 )) && exit 77 # uml-run said SKIP: why
(( rc == 0 )) || { cat "$dir/ctl.out" "$dir/emu.out"; fail "scenario exit $rc"; }
failed=0
t_down=$(guest_val t_down) t_up=$(guest_val t_up) t_op=$(guest_val t_operator) t_re=$(guest_val t_restart)
echo "note: down $t_down, up $t_up, operator $t_op, restart $t_re"
expect "vcan2 went down and came back" \
  '[[ $(guest_val ip_down_exit) == 0 && $(guest_val ip_up_exit) == 0 && -n $t_down && -n $t_up && -n $t_re ]]'
expect "hyqctl survived (alive while down, exit 0 on SIGTERM)" \
  '[[ $(guest_val ctl_alive_after_down) == 1 && $(guest_val ctl_sigterm_exit) == 0 ]]'
expect "said as a FAULT naming the bus, then the safe state" \
  'grep -q "event 5: bus vcan2 down" "$dir/ctl.out" && grep -q "event 7: safe state: bus vcan2 down" "$dir/ctl.out"'
# (the error reaches the HAL as POLLERR, socket_errors, or on its next write, which takes it)
expect "the HAL counted the failed sends (hal stats)" \
  '[[ $(sc_val safe_latched) == 1 ]] && (( $(sc_val tx_errors) > 0 ))'
# No busy loop: CPU per cycle (SYNCs on vcan0 in the log) while vcan2 was down against the 2 s
# before; a process spinning on the dead socket burns CPU without cycles.
tck=$(guest_val clk_tck) tb0=$(guest_val before_t0) tb1=$(guest_val before_t1)
cb=$(guest_val before_ctl_ticks) eb=$(guest_val before_emu_ticks)
td0=$(guest_val down_t0) td1=$(guest_val down_t1) cd=$(guest_val down_ctl_ticks) ed=$(guest_val down_emu_ticks)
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
  'grep -q "text=bus vcan2 up again; the safe state holds until reopened" "$dir/probe.out" && [[ $(guest_val gait_start_exit) == 1 ]] && grep -q "now safe; stop first" "$dir/gait_start.out"'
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
  '[[ $(guest_val ctl2_exit) == 0 ]] && grep -c "event 7:" "$dir/ctl2.out" | grep -qx 1 && [[ $(ctl_result "$dir/ctl2.out" stop) == duration && $(sc_val safe_latched "$dir/ctl2.out") == 0 ]]'
exit "$failed"
