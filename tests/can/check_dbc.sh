#!/usr/bin/env bash
# The DBC without a bus (the HIL checks compare it with real traffic): hal/canbus/hyq.dbc is
# what tools/can/dbc_gen.py writes; cantools reads every message with its cycle time, send type
# and bus (HyqBus), every signal with a comment, the STATE/CMD/IMU signals prefixed, the bus type
# and bit rate. Then a candump log that cantools encodes (every message of the DBC, random
# in-range values, each on the interface its HyqBus names) is decoded by the C codec
# (hyq-canmon --dump -I) and compared by tests/can/dbc_check.py, bus check included. About 2 s.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/hil_lib.sh" # canmon_dropped
py=build/venv/bin/python
need_py "tools/deps.sh test installs it in build/venv" "$py" cantools
need hyq-canmon

python3 tools/can/dbc_gen.py "$tmp/gen.dbc" || fail "dbc_gen.py failed"
if cmp -s "$tmp/gen.dbc" hal/canbus/hyq.dbc; then ok "hal/canbus/hyq.dbc is dbc_gen.py's output"
else bad "hal/canbus/hyq.dbc differs from tools/can/dbc_gen.py's output (edit the script, then: tools/can/dbc_gen.py hal/canbus/hyq.dbc)"
  diff "$tmp/gen.dbc" hal/canbus/hyq.dbc | head -n 10; fi

$py - hal/canbus/hyq.dbc "$tmp/synth.log" <<'PY' || bad "cantools' reading of the DBC (above)"
import random, sys
import cantools
db = cantools.database.load_file(sys.argv[1])
bad = []
attrs = db.dbc.attributes
if attrs.get("BusType") is None or attrs["BusType"].value != "CAN":
    bad.append("BusType is not CAN")
if attrs.get("Baudrate") is None or attrs["Baudrate"].value != 1000000:
    bad.append("Baudrate is not 1000000")
ifs = {"LF": "vcan0", "RF": "vcan1", "LH": "vcan2", "RH": "vcan3", "IMU": "vcan4"}
prefix = {"STATE": "state_", "CMD": "cmd_", "IMU": "imu_", "EMCY": "emcy_", "HB": "hb_",
          "NMT": "nmt_", "SYNC": "sync_"}
for m in db.messages:
    kind = m.name.split("_")[0]
    a = m.dbc.attributes
    if "HyqBus" not in a or a["HyqBus"].value not in list(ifs) + ["all"]:
        bad.append(f"{m.name}: no HyqBus")
    # cantools reads GenMsgCycleTime 0 (event messages) as None
    if m.send_type not in ("Cyclic", "Event"):
        bad.append(f"{m.name}: send type {m.send_type}")
    elif bool(m.cycle_time) != (m.send_type == "Cyclic"):
        bad.append(f"{m.name}: cycle time {m.cycle_time} but {m.send_type}")
    if not m.comment:
        bad.append(f"{m.name}: no comment")
    for s in m.signals:
        if not s.comment:
            bad.append(f"{m.name}.{s.name}: no comment")
        if not s.name.startswith(prefix[kind]):
            bad.append(f"{m.name}.{s.name}: not prefixed {prefix[kind]}")
# The sign conventions are said where they matter.
q = db.get_message_by_name("STATE_LF_KFE").get_signal_by_name("state_q").comment
if "positive" not in q or "negative" not in q:
    bad.append("STATE_LF_KFE.state_q: no sign convention in its comment")
cycles = {m.name: m.cycle_time or 0 for m in db.messages}
for name, want in (("SYNC", 1), ("STATE_RH_KFE", 1), ("CMD_LF_HAA", 1), ("HB_LH_HFE", 100),
                   ("IMU_ACC", 1), ("EMCY_RF_HFE", 0), ("NMT", 0)):
    if cycles[name] != want:
        bad.append(f"{name}: GenMsgCycleTime {cycles[name]}, want {want}")
for b in bad:
    print("FAIL: " + b)
if bad:
    sys.exit(1)
print(f"ok: cantools reads {len(db.messages)} messages with cycle times, send types, buses, "
      "comments and prefixed signals")

# A log of every message, random values the codec accepts, on the interface its bus names.
rng = random.Random(14)
t = 1000.0
with open(sys.argv[2], "w") as f:
    for rep in range(20):
        for m in db.messages:
            v = {}
            for s in m.signals:
                if s.choices:
                    v[s.name] = rng.choice(list(s.choices))
                elif s.length == 1:
                    v[s.name] = 0 if s.name.endswith("reserved") else rng.randint(0, 1)
                else:
                    lo, hi = s.minimum, s.maximum
                    if s.name.startswith("imu_q"):
                        lo, hi = -0.57, 0.57  # a unit quaternion's x, y, z
                    x = rng.uniform(lo, hi)
                    v[s.name] = round(x / s.scale) * s.scale if s.scale != 1 else int(round(x))
            if m.name.startswith("CMD_") and v["cmd_mode"] == 0:
                v["cmd_tau_ff"] = 0  # safe mode carries no torque
            data = m.encode(v, strict=True)
            bus = m.dbc.attributes["HyqBus"].value
            for ifname in (ifs.values() if bus == "all" else [ifs[bus]]):
                t += 0.0001
                f.write(f"({t:.6f}) {ifname} {m.frame_id:03X}#{data.hex().upper()}\n")
PY
(( failed == 0 )) || exit 1
"$BIN/hyq-canmon" --dump -p 0 -I "$tmp/synth.log" >"$tmp/synth.dump" || fail "hyq-canmon -I failed"
tail -n1 "$tmp/synth.dump"
[[ $(canmon_dropped "$tmp/synth.dump") == 0 ]] &&
  ok "the C codec decodes every one of the $(wc -l <"$tmp/synth.log") frames cantools encoded" ||
  bad "the C codec dropped frames cantools encoded"
$py tests/can/dbc_check.py hal/canbus/hyq.dbc "$tmp/synth.log" "$tmp/synth.dump" \
  vcan0,vcan1,vcan2,vcan3,vcan4 || bad "dbc_check.py: the C codec and the DBC differ (above)"
check_done
