#!/usr/bin/env python3
"""Checks hal/canbus/hyq.dbc against the C codec on recorded traffic.

usage: dbc_check.py DBC CANDUMP_LOG CANMON_DUMP [LF,RF,LH,RH[,IMU]]

CANMON_DUMP is `hyq-canmon --dump -p 0 -I CANDUMP_LOG`: one line per frame, decoded by the C
codec. Every frame of the log is decoded with cantools as well and the physical values must
agree (to the resolution); frames the C codec dropped must be unknown to the DBC or out of its
ranges. With the interfaces of the four leg buses (and the IMU's) in that order, every frame
must also be on the bus the DBC's HyqBus attribute names. Prints the message counts; exit 1
on any disagreement.
"""
import re
import sys

import cantools

TOL = {"state_q": 1e-4, "state_qd": 1e-3, "state_tau": 1e-2, "cmd_tau_ff": 1e-2, "imu_qx": 1e-5,
       "imu_qy": 1e-5,
       "imu_qz": 1e-5, "imu_wx": 1e-3, "imu_wy": 1e-3, "imu_wz": 1e-3, "imu_ax": 1e-2,
       "imu_ay": 1e-2, "imu_az": 1e-2}


def main():
    dbc, log, dump = sys.argv[1:4]
    buses = {}  # HyqBus value -> interface
    if len(sys.argv) > 4:
        ifs = sys.argv[4].split(",")
        buses = dict(zip(["LF", "RF", "LH", "RH", "IMU"], ifs))
    db = cantools.database.load_file(dbc)
    frames = []
    with open(log) as f:
        for line in f:
            m = re.match(r"\((\d+\.\d+)\) (\S+) ([0-9A-Fa-f]{3})#([0-9A-Fa-f]*)\s*$", line)
            if m:
                frames.append((int(m.group(3), 16), bytes.fromhex(m.group(4)), m.group(2)))
    c_lines = [l.split() for l in open(dump) if re.match(r"^\d+\.\d+ \S+ [A-Z]+", l)]
    c_lines = [l for l in c_lines if l[2] != "ERROR"]
    if len(c_lines) != len(frames):
        print(f"FAIL: {len(frames)} frames in the log, {len(c_lines)} in the C dump")
        return 1
    bad = 0
    counts = {}
    wrong_bus = 0
    for (fid, data, ifname), c in zip(frames, c_lines):
        kind = c[2]
        kv = dict(x.split("=", 1) for x in c[3:] if "=" in x)
        try:
            msg = db.get_message_by_frame_id(fid)
            dec = msg.decode(data, decode_choices=False)
        except Exception as e:  # unknown id, wrong length
            dec, err = None, e
        if kind == "DROP":
            counts["dropped"] = counts.get("dropped", 0) + 1
            if dec is not None:
                # The DBC decodes what the codec refused: only values outside the DBC ranges
                # (reserved raw -32768, mode 2/3, tau beyond 150 N*m, reserved bit) may do so.
                out_of_range = any(
                    (s.minimum is not None and dec[s.name] < s.minimum - 1e-9)
                    or (s.maximum is not None and dec[s.name] > s.maximum + 1e-9)
                    for s in msg.signals)
                safe_with_tau = (fid & 0x780 == 0x200 and dec.get("cmd_mode") == 0
                                 and dec.get("cmd_tau_ff"))
                if not out_of_range and not safe_with_tau:
                    print(f"FAIL: C dropped 0x{fid:03x} {data.hex()} but the DBC accepts {dec}")
                    bad += 1
            continue
        if dec is None:
            print(f"FAIL: C decoded 0x{fid:03x} {data.hex()} as {kind}, DBC: {err}")
            bad += 1
            continue
        counts[msg.name.split("_")[0]] = counts.get(msg.name.split("_")[0], 0) + 1
        want = msg.dbc.attributes["HyqBus"].value if "HyqBus" in msg.dbc.attributes else None
        if buses and want != "all" and buses.get(want) != ifname:
            wrong_bus += 1
            if wrong_bus <= 5:
                print(f"FAIL: {msg.name} on {ifname}, the DBC's HyqBus says {want} "
                      f"({buses.get(want)})")
            bad += 1
        pairs = {
            "STATE": [("state_q", "q_rad"), ("state_qd", "qd_rad_s"), ("state_tau", "tau_nm"),
                      ("state_seq", "seq")],
            "CMD": [("cmd_mode", "mode"), ("cmd_seq6", "seq6"), ("cmd_tau_ff", "tau_ff_nm")],
            "SYNC": [("sync_counter", "counter")],
            "HB": [("hb_node_state", "state")],
            "EMCY": [("emcy_code", "code"), ("emcy_node_state", "state"), ("emcy_detail", "detail")],
            "NMT": [("nmt_cmd", "cmd"), ("nmt_node", "node")],
            "IMU_QUAT": [("imu_qx", "v1"), ("imu_qy", "v2"), ("imu_qz", "v3"), ("imu_seq", "seq")],
            "IMU_GYRO": [("imu_wx", "v0"), ("imu_wy", "v1"), ("imu_wz", "v2"), ("imu_seq", "seq")],
            "IMU_ACC": [("imu_ax", "v0"), ("imu_ay", "v1"), ("imu_az", "v2"), ("imu_seq", "seq")],
        }[kind]
        for sig, key in pairs:
            cv = float(int(kv[key], 16)) if kv[key].startswith("0x") else float(kv[key])
            if abs(dec[sig] - cv) > TOL.get(sig, 0.0) * 0.51 + 1e-9:
                print(f"FAIL: 0x{fid:03x} {data.hex()}: DBC {sig}={dec[sig]}, C {key}={kv[key]}")
                bad += 1
        if kind == "STATE":
            status = (int(dec["state_node_state"]) | int(dec["state_valve_active"]) << 2
                      | int(dec["state_watchdog_tripped"]) << 3
                      | int(dec["state_sensor_fault"]) << 4
                      | int(dec["state_supply_fault"]) << 5 | int(dec["state_cmd_refused"]) << 6)
            if status != int(kv["status"]):
                print(f"FAIL: 0x{fid:03x}: DBC status {status}, C {kv['status']}")
                bad += 1
    print("dbc_check: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
          + (f"; buses checked ({','.join(buses.values())})" if buses else "")
          + f"; {bad} disagreements")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
