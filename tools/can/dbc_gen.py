#!/usr/bin/env python3
"""Writes hal/canbus/hyq.dbc, the joint bus of docs/can-bus.md for cantools, SavvyCAN, Wireshark.

    dbc_gen.py [OUT]        (default: print to stdout)

The layouts are hal/canbus/canbus.h's, written out here once for all 13 nodes (the twelve joint
boards are the same but for their id, name and sign conventions). tests/can/check_dbc.sh checks
that the checked-in file is this script's output and that cantools reads what it says;
tests/can/dbc_check.py (in the HIL checks) that it decodes recorded traffic exactly as the C
codec does. Edit this script, not the .dbc, then: tools/can/dbc_gen.py hal/canbus/hyq.dbc
"""
import sys

LEGS = ["LF", "RF", "LH", "RH"]
JOINTS = ["HAA", "HFE", "KFE"]
NODES = [f"{leg}_{j}" for leg in LEGS for j in JOINTS]  # node id = index + 1
IMU_NODE = 13
ALL_BOARDS = ",".join(NODES + ["IMU"])
STATES = '0 "boot" 1 "preop" 2 "operational" 3 "fault"'

# What a positive angle means and where the zero is (docs/conventions.md; the URDF's zeros and
# signs), with the stand pose of robot/hyq_model.c, per joint type and leg.
ANGLE = {
    "HAA": "positive = adduction, the foot moves towards the body's midline (every leg); zero = "
           "the leg hanging straight down in the trunk's y-z plane; standing -0.2 (feet out)",
    "HFE": "positive = the thigh swings backwards, the foot towards -x (every leg); zero = the "
           "thigh straight down; standing +0.75 front, -0.75 hind",
    "KFE": "positive = the shank swings backwards relative to the thigh; zero = the leg straight; "
           "front knees bend to negative KFE (standing -1.5), hind knees to positive (+1.5)",
}
TORQUE = ("about the joint axis, positive = turning the joint towards positive q (the "
          "sign of q, of qd and of the command's cmd_tau_ff); a foot pushed by a ground force F "
          "measures tau = tau_g - J^T F statically (docs/conventions.md)")


def bus_of(node_index):
    """The bus of a joint with the four standard leg buses: its leg."""
    return LEGS[node_index // 3]


def main():
    msgs = []  # (id, name, length, sender, [signal lines], cycle_ms, bus, comment, {sig: comment}, [VAL_ lines])

    def sig(name, start, length, signed, scale, offset, lo, hi, unit, receivers):
        sign = "-" if signed else "+"
        return (f' SG_ {name} : {start}|{length}@1{sign} ({fmt(scale)},{fmt(offset)}) '
                f'[{fmt(lo)}|{fmt(hi)}] "{unit}" {receivers}')

    msgs.append((0x000, "NMT", 2, "HYQCTL", [
        sig("nmt_cmd", 0, 8, False, 1, 0, 1, 129, "", ALL_BOARDS),
        sig("nmt_node", 8, 8, False, 1, 0, 0, 13, "", ALL_BOARDS)], 0, "all",
        "NMT: nmt_cmd 0x01 start (preop->operational), 0x80 enter pre-operational, 0x81 reset "
        "(any->boot->preop, clears faults); nmt_node 0 = all. Sent on every bus, on events only "
        "(start-up, the safe state).",
        {"nmt_cmd": "NMT command: 1 start, 128 enter pre-operational, 129 reset.",
         "nmt_node": "Addressed node id (1-12 joints, 13 IMU), 0 = every node on the bus."},
        ['VAL_ 0 nmt_cmd 1 "start" 128 "enter_preop" 129 "reset" ;']))
    msgs.append((0x080, "SYNC", 1, "HYQCTL", [
        sig("sync_counter", 0, 8, False, 1, 0, 0, 255, "", ALL_BOARDS)], 1, "all",
        "SYNC: starts a cycle, every 1 ms on every bus at once; nodes answer with STATE (seq = "
        "sync_counter); the controller answers with CMD (seq6 = sync_counter mod 64).",
        {"sync_counter": "Cycle counter, +1 per SYNC, wraps at 256."}, []))

    def emcy(node_id, name, sender, what, bus):
        return (0x080 + node_id, f"EMCY_{name}", 8, sender, [
            sig("emcy_code", 0, 16, False, 1, 0, 0, 65535, "", "HYQCTL"),
            sig("emcy_err_reg", 16, 8, False, 1, 0, 0, 127, "", "HYQCTL"),
            sig("emcy_node_state", 24, 8, False, 1, 0, 0, 3, "", "HYQCTL"),
            sig("emcy_detail", 32, 32, False, 1, 0, 0, 4294967295, "", "HYQCTL")], 0, bus,
            f"Emergency of {what}: emcy_code 0x0000 error reset, 0x5000 sensor, 0x5100 supply, "
            "0x8250 command timeout (valve went safe; emcy_detail = ms since the last valid "
            "command). On events only.",
            {"emcy_code": "CiA 301 class: 0 error reset, 0x5000 sensor, 0x5100 supply, 0x8250 "
                          "command timeout.",
             "emcy_err_reg": "The status byte's fault bits (STATE bits 3-6) when sent.",
             "emcy_node_state": "Node state when sent: 0 boot, 1 preop, 2 operational, 3 fault.",
             "emcy_detail": "Code-specific; command timeout: ms since the last valid command."},
            [f'VAL_ {0x080 + node_id} emcy_code 0 "error_reset" 20480 "sensor" 20736 "supply" '
             '33360 "cmd_timeout" ;'])

    def heartbeat(node_id, name, sender, bus):
        return (0x700 + node_id, f"HB_{name}", 1, sender, [
            sig("hb_node_state", 0, 8, False, 1, 0, 0, 3, "", "HYQCTL")], 100, bus,
            f"Heartbeat of node {node_id}: every 100 ms and on every change of its state.",
            {"hb_node_state": "Node state: 0 boot, 1 preop, 2 operational, 3 fault."},
            [f"VAL_ {0x700 + node_id} hb_node_state {STATES} ;"])

    for k, node in enumerate(NODES):
        nid = k + 1
        joint = node.split("_")[1]
        bus = bus_of(k)
        low = node.lower()
        st = 0x180 + nid
        msgs.append(emcy(nid, node, node, f"joint {k} ({low})", bus))
        msgs.append((st, f"STATE_{node}", 8, node, [
            sig("state_q", 0, 16, True, 0.0001, 0, -3.2767, 3.2767, "rad", "HYQCTL"),
            sig("state_qd", 16, 16, True, 0.001, 0, -32.767, 32.767, "rad/s", "HYQCTL"),
            sig("state_tau", 32, 16, True, 0.01, 0, -327.67, 327.67, "Nm", "HYQCTL"),
            sig("state_node_state", 48, 2, False, 1, 0, 0, 3, "", "HYQCTL"),
            sig("state_valve_active", 50, 1, False, 1, 0, 0, 1, "", "HYQCTL"),
            sig("state_watchdog_tripped", 51, 1, False, 1, 0, 0, 1, "", "HYQCTL"),
            sig("state_sensor_fault", 52, 1, False, 1, 0, 0, 1, "", "HYQCTL"),
            sig("state_supply_fault", 53, 1, False, 1, 0, 0, 1, "", "HYQCTL"),
            sig("state_cmd_refused", 54, 1, False, 1, 0, 0, 1, "", "HYQCTL"),
            sig("state_reserved", 55, 1, False, 1, 0, 0, 0, "", "HYQCTL"),
            sig("state_seq", 56, 8, False, 1, 0, 0, 255, "", "HYQCTL")], 1, bus,
            f"State of joint {k} ({low}) answering the SYNC with counter state_seq, on the "
            f"{bus} bus. Raw -32768 in q, qd, tau is invalid.",
            {"state_q": f"{joint} angle, rad: {ANGLE[joint]}.",
             "state_qd": f"{joint} angular velocity, rad/s, the time derivative of state_q "
                         "(same sign).",
             "state_tau": f"Measured {joint} torque, N m, {TORQUE}.",
             "state_node_state": "Node state: 0 boot, 1 preop, 2 operational, 3 fault.",
             "state_valve_active": "1: the valve applies a commanded torque.",
             "state_watchdog_tripped": "1: the command watchdog tripped (latched until NMT "
                                       "reset).",
             "state_sensor_fault": "1: a sensor reading was not finite (q, qd, tau sent as 0).",
             "state_supply_fault": "1: hydraulic supply pressure low.",
             "state_cmd_refused": "1: the last command frame to this node did not decode.",
             "state_reserved": "Always 0.",
             "state_seq": "The SYNC counter this state answers; any other value is stale."},
            [f"VAL_ {st} state_node_state {STATES} ;"]))
        cm = 0x200 + nid
        msgs.append((cm, f"CMD_{node}", 3, "HYQCTL", [
            sig("cmd_mode", 0, 2, False, 1, 0, 0, 1, "", node),
            sig("cmd_seq6", 2, 6, False, 1, 0, 0, 63, "", node),
            sig("cmd_tau_ff", 8, 16, True, 0.01, 0, -150, 150, "Nm", node)], 1, bus,
            f"Command to joint {k} ({low}), once per cycle after its state, on the {bus} bus: "
            "cmd_mode 0 safe (valve damping, cmd_tau_ff must be 0), 1 torque; cmd_tau_ff "
            "beyond +-150 Nm is refused by the board.",
            {"cmd_mode": "0 safe (the valve's hydraulic damping, no commanded torque), 1 torque; "
                         "2 and 3 are refused.",
             "cmd_seq6": "SYNC counter mod 64 of the state this command answers; other values "
                         "are stale and ignored.",
             "cmd_tau_ff": f"Commanded {joint} torque, N m, {TORQUE}. 0 in safe mode."},
            [f'VAL_ {cm} cmd_mode 0 "safe" 1 "torque" ;']))
        msgs.append(heartbeat(nid, node, node, bus))

    imu = IMU_NODE
    msgs.append(emcy(imu, "IMU", "IMU", "the IMU board (node 13)", "IMU"))
    msgs.append((0x180 + imu, "IMU_QUAT", 8, "IMU", [
        sig("imu_qx", 0, 16, True, 0.000030517578125, 0, -1, 1, "", "HYQCTL"),
        sig("imu_qy", 16, 16, True, 0.000030517578125, 0, -1, 1, "", "HYQCTL"),
        sig("imu_qz", 32, 16, True, 0.000030517578125, 0, -1, 1, "", "HYQCTL"),
        sig("imu_node_state", 48, 2, False, 1, 0, 0, 3, "", "HYQCTL"),
        sig("imu_sensor_fault", 52, 1, False, 1, 0, 0, 1, "", "HYQCTL"),
        sig("imu_seq", 56, 8, False, 1, 0, 0, 255, "", "HYQCTL")], 1, "IMU",
        "Trunk orientation, world <- trunk, unit quaternion with w >= 0 implied: w = sqrt(1 - "
        "qx^2 - qy^2 - qz^2); qx^2 + qy^2 + qz^2 > 1 is invalid. On the IMU bus, every SYNC.",
        {"imu_qx": "Quaternion x (world <- trunk; w >= 0 implied).",
         "imu_qy": "Quaternion y (world <- trunk; w >= 0 implied).",
         "imu_qz": "Quaternion z (world <- trunk; w >= 0 implied).",
         "imu_node_state": "Node state: 0 boot, 1 preop, 2 operational, 3 fault.",
         "imu_sensor_fault": "1: the sample is not valid.",
         "imu_seq": "The SYNC counter this sample answers."},
        [f"VAL_ {0x180 + imu} imu_node_state {STATES} ;"]))
    for base, name, sigs, unit, what in (
            (0x280, "IMU_GYRO", ("imu_wx", "imu_wy", "imu_wz"), "rad/s",
             "Angular velocity of the trunk, rad/s, in the trunk frame (x forward, y left, "
             "z up), right-handed: positive = counter-clockwise about the axis."),
            (0x380, "IMU_ACC", ("imu_ax", "imu_ay", "imu_az"), "m/s^2",
             "Specific force (acceleration minus gravity), m/s^2, in the trunk frame: standing "
             "level reads +9.81 on z.")):
        scale, rng = (0.001, 32.767) if name == "IMU_GYRO" else (0.01, 327.67)
        msgs.append((base + imu, name, 7, "IMU", [
            sig(sigs[0], 0, 16, True, scale, 0, -rng, rng, unit, "HYQCTL"),
            sig(sigs[1], 16, 16, True, scale, 0, -rng, rng, unit, "HYQCTL"),
            sig(sigs[2], 32, 16, True, scale, 0, -rng, rng, unit, "HYQCTL"),
            sig("imu_seq", 48, 8, False, 1, 0, 0, 255, "", "HYQCTL")], 1, "IMU",
            f"{what} On the IMU bus, every SYNC.",
            {sigs[0]: f"{what.split(',')[0]}, x.", sigs[1]: f"{what.split(',')[0]}, y.",
             sigs[2]: f"{what.split(',')[0]}, z.",
             "imu_seq": "The SYNC counter this sample answers."}, []))
    msgs.append(heartbeat(imu, "IMU", "IMU", "IMU"))

    out = []
    w = out.append
    w('VERSION "hyq-joint-bus 2"')
    w("")
    w("NS_ :\n\tCM_\n\tBA_DEF_\n\tBA_\n\tVAL_\n\tBA_DEF_DEF_")
    w("")
    w("BS_:")
    w("")
    w("BU_: HYQCTL IMU " + " ".join(NODES))
    w("")
    for mid, name, length, sender, sigs, *_ in msgs:
        w(f"BO_ {mid} {name}: {length} {sender}")
        out.extend(sigs)
        w("")
    w('CM_ "HyQ joint bus (docs/can-bus.md): 12 hydraulic valve boards, node id = joint + 1, '
      'classic CAN at 1 Mbit/s, SYNC-driven 1 kHz cycle. Five buses: one per leg (LF, RF, LH, '
      'RH: the HAL URL socketcan://can0,can1,can2,can3 in that order; with n joint buses joint '
      'j is on bus floor(j*n/12)) and the IMU board alone on a fifth (?imu=can4). The message '
      'attribute HyqBus names the bus a message travels on (all: every bus). Written by '
      'tools/can/dbc_gen.py from hal/canbus/canbus.h; tests/can/dbc_check.py checks it against '
      'the C codec.";')
    w('CM_ BU_ HYQCTL "The controller (hyqctl through the SocketCAN HAL backend): NMT master, '
      'SYNC producer, on every bus.";')
    w('CM_ BU_ IMU "Optional IMU board, node 13, alone on its own bus (socketcan://...?imu=IF): '
      'answers each SYNC with IMU_QUAT, IMU_GYRO, IMU_ACC (trunk frame). No commands, no '
      'watchdog.";')
    for k, node in enumerate(NODES):
        w(f'CM_ BU_ {node} "Valve board of joint {k} ({node.lower()}), node {k + 1}, on the '
          f'{bus_of(k)} bus (bus {k // 3} of 4).";')
    for mid, name, length, sender, sigs, cycle, bus, comment, sig_cm, vals in msgs:
        w(f'CM_ BO_ {mid} "{comment}";')
        for s, c in sig_cm.items():
            w(f'CM_ SG_ {mid} {s} "{c}";')
    w('BA_DEF_  "BusType" STRING ;')
    w('BA_DEF_  "Baudrate" INT 0 1000000;')
    w('BA_DEF_ BO_  "GenMsgCycleTime" INT 0 65535;')
    w('BA_DEF_ BO_  "GenMsgSendType" ENUM  "Cyclic","Event";')
    w('BA_DEF_ BO_  "HyqBus" STRING ;')
    w('BA_DEF_DEF_  "BusType" "CAN";')
    w('BA_DEF_DEF_  "Baudrate" 1000000;')
    w('BA_DEF_DEF_  "GenMsgCycleTime" 0;')
    w('BA_DEF_DEF_  "GenMsgSendType" "Event";')
    w('BA_DEF_DEF_  "HyqBus" "";')
    w('BA_ "BusType" "CAN";')
    w('BA_ "Baudrate" 1000000;')
    for mid, name, length, sender, sigs, cycle, bus, *_ in msgs:
        w(f'BA_ "GenMsgCycleTime" BO_ {mid} {cycle};')
        w(f'BA_ "GenMsgSendType" BO_ {mid} {0 if cycle else 1};')
        w(f'BA_ "HyqBus" BO_ {mid} "{bus}";')
    for *_, vals in msgs:
        out.extend(vals)
    text = "\n".join(out) + "\n"
    if len(sys.argv) > 1:
        with open(sys.argv[1], "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


def fmt(v):
    """A number as the .dbc writes it: integers without a point, others as given."""
    if isinstance(v, int) or float(v).is_integer():
        return str(int(v))
    return repr(float(v))


if __name__ == "__main__":
    sys.exit(main())
