#!/usr/bin/env python3
"""Checks hal/canbus/hyq.dbc against the C codec on recorded traffic.

usage: dbc_check.py DBC CANDUMP_LOG CANMON_DUMP

CANMON_DUMP is `hyq-canmon --dump -e 0 -l CANDUMP_LOG`: one line per frame, decoded by the C
codec. Every frame of the log is decoded with cantools as well and the physical values must
agree (to the resolution); frames the C codec dropped must be unknown to the DBC or out of its
ranges. Prints the message counts; exit 1 on any disagreement.
"""
import re
import sys

import cantools

TOL = {"q": 1e-4, "qd": 1e-3, "tau": 1e-2, "tau_ff": 1e-2, "imu_qx": 1e-5, "imu_qy": 1e-5,
       "imu_qz": 1e-5, "imu_wx": 1e-3, "imu_wy": 1e-3, "imu_wz": 1e-3, "imu_ax": 1e-2,
       "imu_ay": 1e-2, "imu_az": 1e-2}


def main():
    dbc, log, dump = sys.argv[1:4]
    db = cantools.database.load_file(dbc)
    frames = []
    with open(log) as f:
        for line in f:
            m = re.match(r"\((\d+\.\d+)\) (\S+) ([0-9A-Fa-f]{3})#([0-9A-Fa-f]*)\s*$", line)
            if m:
                frames.append((int(m.group(3), 16), bytes.fromhex(m.group(4))))
    c_lines = [l.split() for l in open(dump) if re.match(r"^\d+\.\d+ \S+ [A-Z]+", l)]
    c_lines = [l for l in c_lines if l[2] != "ERROR"]
    if len(c_lines) != len(frames):
        print(f"FAIL: {len(frames)} frames in the log, {len(c_lines)} in the C dump")
        return 1
    bad = 0
    counts = {}
    for (fid, data), c in zip(frames, c_lines):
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
                safe_with_tau = fid & 0x780 == 0x200 and dec.get("mode") == 0 and dec.get("tau_ff")
                if not out_of_range and not safe_with_tau:
                    print(f"FAIL: C dropped 0x{fid:03x} {data.hex()} but the DBC accepts {dec}")
                    bad += 1
            continue
        if dec is None:
            print(f"FAIL: C decoded 0x{fid:03x} {data.hex()} as {kind}, DBC: {err}")
            bad += 1
            continue
        counts[msg.name.split("_")[0]] = counts.get(msg.name.split("_")[0], 0) + 1
        pairs = {
            "STATE": [("q", "q_rad"), ("qd", "qd_rad_s"), ("tau", "tau_nm"), ("seq", "seq")],
            "CMD": [("mode", "mode"), ("seq6", "seq6"), ("tau_ff", "tau_ff_nm")],
            "SYNC": [("sync_counter", "counter")],
            "HB": [("hb_node_state", "state")],
            "EMCY": [("emcy_code", "code"), ("emcy_node_state", "state"), ("emcy_detail", "detail")],
            "NMT": [("nmt_cmd", "cmd"), ("nmt_node", "node")],
            "IMU_QUAT": [("imu_qx", "v1"), ("imu_qy", "v2"), ("imu_qz", "v3"), ("seq", "seq")],
            "IMU_GYRO": [("imu_wx", "v0"), ("imu_wy", "v1"), ("imu_wz", "v2"), ("seq", "seq")],
            "IMU_ACC": [("imu_ax", "v0"), ("imu_ay", "v1"), ("imu_az", "v2"), ("seq", "seq")],
        }[kind]
        for sig, key in pairs:
            cv = float(int(kv[key], 16)) if kv[key].startswith("0x") else float(kv[key])
            if abs(dec[sig] - cv) > TOL.get(sig, 0.0) * 0.51 + 1e-9:
                print(f"FAIL: 0x{fid:03x} {data.hex()}: DBC {sig}={dec[sig]}, C {key}={kv[key]}")
                bad += 1
        if kind == "STATE":
            status = (int(dec["node_state"]) | int(dec["valve_active"]) << 2
                      | int(dec["watchdog_tripped"]) << 3 | int(dec["sensor_fault"]) << 4
                      | int(dec["supply_fault"]) << 5 | int(dec["cmd_refused"]) << 6)
            if status != int(kv["status"]):
                print(f"FAIL: 0x{fid:03x}: DBC status {status}, C {kv['status']}")
                bad += 1
    print("dbc_check: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
          + f"; {bad} disagreements")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
