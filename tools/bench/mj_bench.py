#!/usr/bin/env python3
"""MuJoCo side of the peer benchmark (tools/bench/peer_bench.py): the scenario of
tests/sim/bench_sim.c (tests/sim/stepping.h: open-loop diagonal stepping on PD kp 500, kd 10,
knees +-0.3 rad at 1.5 Hz, 1 kHz, 10 s, an 11 cm platform 0.6 m ahead) on the MJCF that
tools/bench/gen_mjcf.py writes from the project's URDF table.

usage: mj_bench.py MODE XML [--stand-pose a,b,...]
  check    mass, standing foot forces (3 s of PD at the stand pose, mean of the last 0.5 s),
           max foot penetration while stepping; XML with position actuators
  physics  one 10 s run, physics only: the PD in MuJoCo's position actuators, the targets
           precomputed, stepped by mujoco.rollout (a C loop); XML with position actuators
  pypd     one 10 s run with the PD loop in Python (and the rig's 5 ms valve lag), torques
           through motor actuators; XML with motor actuators
One JSON line on stdout.
"""
import json
import math
import sys
import time

import numpy as np

try:
    import mujoco
    from mujoco import rollout
except ImportError as e:  # the driver checks this first; say it plainly if run by hand
    sys.stderr.write("mj_bench.py: mujoco not importable: %s\n" % e)
    sys.exit(3)

STEPS = 10000
DT_S = 0.001
KP, KD = 500.0, 10.0
TAU_MAX_NM = 150.0
VALVE_TAU_S = 0.005
FRONT = (True, True, False, False)  # LF RF LH RH
DEFAULT_STAND = [-0.2, 0.75, -1.5, -0.2, 0.75, -1.5, -0.2, -0.75, 1.5, -0.2, -0.75, 1.5]


def stepping_targets(stand, n):
    """tests/sim/stepping.h, vectorised: q_des for k = 0 .. n-1 (t = k ms)."""
    t = np.arange(n) * DT_S
    q = np.tile(np.asarray(stand, dtype=float), (n, 1))
    for leg in range(4):
        diag = leg in (0, 3)
        phase = np.sin(2.0 * math.pi * 1.5 * t + (0.0 if diag else math.pi))
        lift = np.where(phase > 0.0, 0.3 * phase, 0.0)
        s = 1.0 if FRONT[leg] else -1.0
        q[:, 3 * leg + 2] += -s * lift
        q[:, 3 * leg + 1] += 0.5 * s * lift
    return q


def initial_qpos(m, stand):
    """Trunk level at the height where the lowest foot sphere touches z = 0 (as the rig)."""
    d = mujoco.MjData(m)
    d.qpos[:] = 0.0
    d.qpos[3] = 1.0
    d.qpos[7:19] = stand
    mujoco.mj_kinematics(m, d)
    zmin = min(d.geom_xpos[g][2] - m.geom_size[g][0] for g in foot_geoms(m))
    d.qpos[2] = -zmin
    return d.qpos.copy()


def foot_geoms(m):
    return [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n + "_foot") for n in ("lf", "rf", "lh", "rh")]


def contact_stats(m, d, feet):
    """World-z force per foot and the deepest foot penetration of this step."""
    fz = [0.0] * 4
    pen = 0.0
    f6 = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        for leg, g in enumerate(feet):
            if c.geom1 == g or c.geom2 == g:
                mujoco.mj_contactForce(m, d, i, f6)
                fw = c.frame.reshape(3, 3).T @ f6[:3]  # contact frame rows: normal first
                # The force acts on geom2 along the normal (from geom1 to geom2): sign it for the foot.
                fz[leg] += fw[2] if c.geom2 == g else -fw[2]
                pen = max(pen, -c.dist)
    return fz, pen


def run_check(xml, stand):
    m = mujoco.MjModel.from_xml_path(xml)
    d = mujoco.MjData(m)
    feet = foot_geoms(m)
    d.qpos[:] = initial_qpos(m, stand)
    stand_h = d.qpos[2]
    fz_acc, n = np.zeros(4), 0
    for k in range(3000):
        d.ctrl[:] = stand
        mujoco.mj_step(m, d)
        if k >= 2500:
            fz, _ = contact_stats(m, d, feet)
            fz_acc += fz
            n += 1
    trunk_z_stand = float(d.qpos[2])
    d2 = mujoco.MjData(m)
    d2.qpos[:] = initial_qpos(m, stand)
    q = stepping_targets(stand, STEPS)
    pen_max = 0.0
    for k in range(STEPS):
        d2.ctrl[:] = q[k]
        mujoco.mj_step(m, d2)
        pen_max = max(pen_max, contact_stats(m, d2, feet)[1])
    fz = fz_acc / n
    return {"mujoco": mujoco.__version__, "total_mass_kg": float(np.sum(m.body_mass)),
            "gravity_m_s2": float(-m.opt.gravity[2]), "stand_height_m": float(stand_h),
            "trunk_z_end_m": trunk_z_stand, "foot_fz_n": [float(x) for x in fz],
            "sum_fz_n": float(np.sum(fz)), "max_foot_penetration_stepping_m": pen_max,
            "trunk_z_stepping_end_m": float(d2.qpos[2])}


def run_physics(xml, stand):
    m = mujoco.MjModel.from_xml_path(xml)
    d = mujoco.MjData(m)
    d.qpos[:] = initial_qpos(m, stand)
    mujoco.mj_forward(m, d)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.zeros(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, x0, spec)
    ctrl = stepping_targets(stand, STEPS)[None, :, :]
    out = np.zeros((1, STEPS, x0.size))
    sens = np.zeros((1, STEPS, m.nsensordata))
    t0, c0 = time.perf_counter(), time.thread_time()
    rollout.rollout(m, d, x0[None, :], ctrl, state=out, sensordata=sens)
    wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
    # fullphysics state: time, qpos, ...; trunk z is qpos[2]
    return {"mujoco": mujoco.__version__, "sim_time_s": STEPS * DT_S, "wall_time_s": wall,
            "cpu_time_s": cpu, "steps": STEPS, "trunk_z_end_m": float(out[0, -1, 1 + 2])}


def run_pypd(xml, stand):
    m = mujoco.MjModel.from_xml_path(xml)
    d = mujoco.MjData(m)
    d.qpos[:] = initial_qpos(m, stand)
    alpha = 1.0 - math.exp(-DT_S / VALVE_TAU_S)
    # The open-loop targets are a function of time only (as in stepping.h): computed ahead, so
    # the loop does what a controller in Python would do each tick: read q, qd; PD; lag; write.
    q_des = stepping_targets(stand, STEPS)
    tau = np.zeros(12)
    cmd = np.zeros(12)
    qpos, qvel, ctrl = d.qpos, d.qvel, d.ctrl
    t0, c0 = time.perf_counter(), time.thread_time()
    for k in range(STEPS):
        np.subtract(q_des[k], qpos[7:19], out=cmd)
        cmd *= KP
        cmd -= KD * qvel[6:18]
        np.clip(cmd, -TAU_MAX_NM, TAU_MAX_NM, out=cmd)
        tau += alpha * (cmd - tau)
        ctrl[:] = tau
        mujoco.mj_step(m, d)
    wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
    return {"mujoco": mujoco.__version__, "sim_time_s": STEPS * DT_S, "wall_time_s": wall,
            "cpu_time_s": cpu, "steps": STEPS, "trunk_z_end_m": float(d.qpos[2])}


def main():
    if len(sys.argv) not in (3, 5) or sys.argv[1] not in ("check", "physics", "pypd"):
        sys.stderr.write(__doc__)
        sys.exit(2)
    stand = DEFAULT_STAND
    if len(sys.argv) == 5:
        if sys.argv[3] != "--stand-pose":
            sys.stderr.write("mj_bench.py: unknown option %s\n" % sys.argv[3])
            sys.exit(2)
        try:
            stand = [float(x) for x in sys.argv[4].split(",")]
        except ValueError:
            stand = []
        if len(stand) != 12 or not all(math.isfinite(x) for x in stand):
            sys.stderr.write("mj_bench.py: bad --stand-pose '%s' (12 finite angles)\n" % sys.argv[4])
            sys.exit(2)
    fn = {"check": run_check, "physics": run_physics, "pypd": run_pypd}[sys.argv[1]]
    print(json.dumps(fn(sys.argv[2], stand)))


if __name__ == "__main__":
    main()
