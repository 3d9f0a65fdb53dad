"""hyq-log fig4: Fig. 4 of Focchi et al. from any LCM log with the controller's status.

Left, per plotted leg: Z of the foot reference (red), of the actual foot (blue) and the reflex
component of the reference (black, offset by -0.05 m), the reflex shaded grey. Right, per leg:
the X-Z path of the reference and of the actual foot, the reflex part drawn over a grey band.

World frame ("truth"): the simulator's foot positions (HYQ_SIM_TRUTH), the reference mapped to
the world by adding the controller's tracking error (reference - measured, both from its own
kinematics) to them, as tools/trial/fig4.py did. Without truth (a hyqctl run on the robot or on
the bus) "odometry", the paper's way: a frame fixed to the ground where the window (or the
trot, if later) starts, the trunk moved by minus the mean motion of the loaded stance feet (as
the controller's own odometry), turned by the IMU's yaw when the log has HYQ_STATE, the ground
under the standing feet at Z = 0. Both from HYQ_STATUS: foot_ref_m, foot_meas_m (hip-relative,
horizontal frame), reflex_offset_m, reflex_active, swing, grf_horiz_n, roll and pitch."""
import json
import math
import struct
import sys

from . import UsageError, lcmlog
from .lcmdef import LEGS

CH_STATUS, CH_TRUTH, CH_EVENT, CH_STATE = "HYQ_STATUS", "HYQ_SIM_TRUTH", "HYQ_EVENT", "HYQ_STATE"
# HAA origins in the trunk frame (docs/conventions.md): the hip-relative feet of the status
# become trunk-relative for the odometry.
HIP_XY_M = ((0.3735, 0.207), (0.3735, -0.207), (-0.3735, 0.207), (-0.3735, -0.207))
RFX_PLOT_OFFSET_M = -0.05
LOADED_N = 100.0  # vertical foot force over which a foot counts as standing (weight ~830 N)


def _np():
    try:
        import numpy
        return numpy
    except ImportError:
        raise lcmlog.LogError("fig4 needs numpy and matplotlib (Debian: python3-numpy "
                              "python3-matplotlib)") from None


def load(reg, path, window=None):
    """The status (and truth, yaw, reflex events) of a log; with window (t0, t1) in s only the
    samples inside it (utime, the first field of every type, is read before decoding)."""
    np = _np()
    st_type = reg.by_name["ctl_status_t"][0]
    tr_type = reg.by_name["sim_truth_t"][0]
    ev_type = reg.by_name["event_t"][0]
    rs_type = reg.by_name["robot_state_t"][0]
    st, tr, rfx_events, yaw = [], [], [], []
    bad = 0
    with lcmlog.Reader(path) as rd:
        for e in rd:
            if e.channel not in (CH_STATUS, CH_TRUTH, CH_EVENT, CH_STATE):
                continue
            if window is not None and e.channel != CH_EVENT and len(e.data) >= 16:
                t_s = struct.unpack_from(">q", e.data, 8)[0] / 1e6
                if not window[0] <= t_s <= window[1]:
                    continue
            td, m = reg.decode(e.data)
            if e.channel == CH_STATUS and td is st_type:
                st.append((m["utime"], m["foot_ref_m"], m["foot_meas_m"], m["reflex_offset_m"],
                           m["reflex_active"], m["swing"], m["touchdown"], m["roll_rad"],
                           m["pitch_rad"], m["gait_running"], m["grf_horiz_n"], m["grf_valid"]))
            elif e.channel == CH_TRUTH and td is tr_type:
                tr.append((m["utime"], m["foot_pos_m"], m["obstacle_height_m"], m["obstacle_x_m"]))
            elif e.channel == CH_STATE and td is rs_type:
                w, x, y, z = m["imu_quat_wxyz"]
                yaw.append((m["utime"], math.atan2(2.0 * (x * y + w * z), 1.0 - 2.0 * (y * y + z * z))))
            elif e.channel == CH_EVENT and td is ev_type:
                if m["kind"] == ev_type.consts["KIND_REFLEX_START"] and 0 <= m["leg"] < 4:
                    rfx_events.append((m["utime"] / 1e6, m["leg"]))
            else:
                bad += 1
        for w in rd.warnings:
            print("hyq-log: " + w, file=sys.stderr)
    if bad:
        print(f"hyq-log: {bad} messages on {CH_STATUS}/{CH_TRUTH}/{CH_EVENT} not decodable as "
              "their types: ignored", file=sys.stderr)
    if len(st) < 2:
        raise lcmlog.LogError(f"{path}: no {CH_STATUS} messages (ctl_status_t)"
                              + (" in the window" if window else "")
                              + ": fig4 needs the controller's status")
    st.sort(key=lambda r: r[0])
    d = {"t": np.array([r[0] for r in st], dtype=float) / 1e6,
         "ref": np.array([r[1] for r in st], dtype=float).reshape(-1, 4, 3),
         "meas": np.array([r[2] for r in st], dtype=float).reshape(-1, 4, 3),
         "rfx_off": np.array([r[3] for r in st], dtype=float).reshape(-1, 4, 3),
         "rfx": np.array([r[4] for r in st], dtype=int) != 0,
         "swing": np.array([r[5] for r in st], dtype=int) != 0,
         "td": np.array([r[6] for r in st], dtype=int) != 0,
         "roll": np.array([r[7] for r in st], dtype=float),
         "pitch": np.array([r[8] for r in st], dtype=float),
         "running": np.array([r[9] for r in st], dtype=int) != 0,
         "grf_z": np.array([r[10] for r in st], dtype=float).reshape(-1, 4, 3)[:, :, 2],
         "grf_ok": np.array([r[11] for r in st], dtype=int) != 0,
         "rfx_events": rfx_events, "truth": None, "yaw": np.zeros(len(st))}
    if yaw:  # the IMU's heading at each status sample (HYQ_STATE), for the odometry
        yaw.sort(key=lambda r: r[0])
        ty = np.array([r[0] for r in yaw], dtype=float) / 1e6
        i = np.clip(np.searchsorted(ty, d["t"]), 0, len(ty) - 1)
        d["yaw"] = np.unwrap(np.array([r[1] for r in yaw]))[i]
    if tr:
        tr.sort(key=lambda r: r[0])
        d["truth"] = {"t": np.array([r[0] for r in tr], dtype=float) / 1e6,
                      "foot": np.array([r[1] for r in tr], dtype=float).reshape(-1, 4, 3),
                      "obstacle_height_m": tr[-1][2], "obstacle_x_m": tr[-1][3]}
    return d


def scan(reg, path):
    """Time, reflex_active and gait_running of every status message, read at their offsets
    without decoding the rest (a whole log in little memory): where the reflexes are."""
    import array
    np = _np()
    td, cls = reg.by_name["ctl_status_t"]
    fp, size = cls._get_packed_fingerprint(), 8 + td.size
    o_t, o_r, o_g = td.offsets["utime"], td.offsets["reflex_active"], td.offsets["gait_running"]
    t, rfx, running = array.array("q"), array.array("b"), array.array("b")
    with lcmlog.Reader(path) as rd:
        for e in rd:
            if e.channel != CH_STATUS or len(e.data) != size or e.data[:8] != fp:
                continue
            t.append(struct.unpack_from(">q", e.data, o_t)[0])
            rfx.extend(struct.unpack_from(">4b", e.data, o_r))
            running.append(struct.unpack_from(">b", e.data, o_g)[0])
    if len(t) < 2:
        raise lcmlog.LogError(f"{path}: no {CH_STATUS} messages (ctl_status_t): fig4 needs the "
                              "controller's status")
    t = np.frombuffer(t, dtype=np.int64) / 1e6
    order = np.argsort(t, kind="stable")
    rfx = np.frombuffer(rfx, dtype=np.int8).reshape(-1, 4)[order] != 0
    return t[order], rfx, np.frombuffer(running, dtype=np.int8)[order] != 0


def reflex_intervals(t, active):
    """[(start_s, end_s)] of the runs of active."""
    np = _np()
    a = np.concatenate(([False], active, [False])).astype(int)
    starts = np.flatnonzero(np.diff(a) == 1)
    ends = np.flatnonzero(np.diff(a) == -1) - 1
    return [(float(t[s]), float(t[e])) for s, e in zip(starts, ends)]


def world_truth(d):
    """Actual and reference feet (N, 4, 3) in the simulator's world, NaN where no truth sample
    is within 2 ms of the status."""
    np = _np()
    tt, foot = d["truth"]["t"], d["truth"]["foot"]
    i = np.clip(np.searchsorted(tt, d["t"]), 1, len(tt) - 1)
    i = np.where(np.abs(tt[i - 1] - d["t"]) < np.abs(tt[i] - d["t"]), i - 1, i)
    act = foot[i].copy()
    act[np.abs(tt[i] - d["t"]) > 0.002] = np.nan
    ref = act + (d["ref"] - d["meas"])
    return act, ref


def world_odometry(d):
    """Actual and reference feet (N, 4, 3) in a frame fixed to the ground where the trot starts,
    or where the samples (the window) start if it runs already (X along the heading there,
    trunk X = 0, the standing feet's mean Z = 0)."""
    np = _np()
    k0 = int(np.argmax(d["running"])) if d["running"].any() else 0
    cr, sr = np.cos(d["roll"]), np.sin(d["roll"])
    cp, sp = np.cos(d["pitch"]), np.sin(d["pitch"])
    hip = np.zeros((len(d["t"]), 4, 3))
    for leg, (hx, hy) in enumerate(HIP_XY_M):
        # horizontal <- trunk is Ry(pitch) Rx(roll) (firmware/kin.c); the hip has z = 0
        hip[:, leg, 0] = cp * hx + sp * sr * hy
        hip[:, leg, 1] = cr * hy
        hip[:, leg, 2] = -sp * hx + cp * sr * hy
    # the horizontal frame turns with the trunk's heading, the world does not: turn by the
    # IMU's yaw since the frame's origin (0 if the log has no HYQ_STATE)
    yaw = d["yaw"] - d["yaw"][k0]
    cy, sy = np.cos(yaw)[:, None], np.sin(yaw)[:, None]

    def turn(v):
        return np.stack([cy * v[:, :, 0] - sy * v[:, :, 1], sy * v[:, :, 0] + cy * v[:, :, 1],
                         v[:, :, 2]], axis=2)

    body = turn(hip + d["meas"])
    body_ref = turn(hip + d["ref"])
    # a foot that stands still: in the CPG's stance and loaded (the estimated vertical force;
    # the stance flag alone holds a foot still in the air after an early touchdown)
    stance = ~d["swing"] & d["grf_ok"] & (d["grf_z"] > LOADED_N) & ~d["rfx"]
    both = stance[1:] & stance[:-1]
    step = np.where(both[:, :, None], body[1:] - body[:-1], 0.0)
    n = both.sum(axis=1)
    dp = np.where(n[:, None] > 0, -step.sum(axis=1) / np.maximum(n, 1)[:, None], 0.0)
    p = np.vstack([np.zeros((1, 3)), np.cumsum(dp, axis=0)])
    act = p[:, None, :] + body
    ref = p[:, None, :] + body_ref
    st0 = stance[k0]
    z0 = float(np.mean(act[k0, st0, 2])) if st0.any() else float(np.mean(act[k0, :, 2]))
    off = np.array([p[k0, 0], p[k0, 1], z0])
    return act - off, ref - off


def choose_legs(spec, fired):
    if spec.lower() == "auto":
        legs = [leg for leg in range(4) if fired[leg]]
        return legs or [0, 1]
    legs = []
    for item in spec.split(","):
        item = item.strip().upper()
        if item not in LEGS:
            raise UsageError(f"--leg '{item}': want auto or legs of {', '.join(LEGS)}")
        if LEGS.index(item) not in legs:
            legs.append(LEGS.index(item))
    if not legs:
        raise UsageError("--leg needs a leg")
    return legs


def run(reg, a):
    if not a.out.lower().endswith(".png"):
        raise UsageError(f"--out {a.out}: want a .png file")
    window = None
    if a.window:
        try:
            t0, t1 = (float(x) for x in a.window.split(":"))
        except ValueError:
            raise UsageError(f"--window '{a.window}': want T0:T1 in seconds") from None
        if not t1 > t0:
            raise UsageError(f"--window '{a.window}': T1 must be after T0")
        window = (t0, t1)
    np = _np()
    if window is None:  # find the reflexes first, then decode only around them
        ts, rfx_s, run_s = scan(reg, a.log)
        intervals = [reflex_intervals(ts, rfx_s[:, leg]) for leg in range(4)]
        legs = choose_legs(a.leg, [len(iv) > 0 for iv in intervals])
        mine = sorted(iv for leg in legs for iv in intervals[leg])
        if mine:
            window = (mine[0][0] - 1.5, mine[-1][1] + 3.0)
        else:
            t0 = float(ts[int(np.argmax(run_s))]) if run_s.any() else float(ts[0])
            window = (t0, t0 + 5.0)
        d = load(reg, a.log, window)
    else:
        d = load(reg, a.log, window)
        intervals = [reflex_intervals(d["t"], d["rfx"][:, leg]) for leg in range(4)]
        legs = choose_legs(a.leg, [len(iv) > 0 for iv in intervals])
    t = d["t"]
    if a.world == "truth" and d["truth"] is None:
        raise lcmlog.LogError(f"{a.log}: --world truth, but the log has no {CH_TRUTH}")
    world = "truth" if a.world == "truth" or (a.world == "auto" and d["truth"] is not None) \
        else "odometry"
    act, ref = world_truth(d) if world == "truth" else world_odometry(d)
    ref[~d["running"]] = np.nan  # no trot, no foot reference (the status carries zeros)
    window = (max(window[0], float(t[0])), min(window[1], float(t[-1])))
    w = (t >= window[0]) & (t <= window[1])
    if w.sum() < 2:
        raise UsageError(f"the window {window[0]:.3f}:{window[1]:.3f} s holds no status samples")
    obstacle = None
    if world == "truth" and d["truth"]["obstacle_height_m"] > 0:
        obstacle = (d["truth"]["obstacle_x_m"], d["truth"]["obstacle_height_m"])

    data = {"log": a.log, "world": world, "legs": [LEGS[leg] for leg in legs],
            "window_s": list(window),
            "odometry_origin_s": None if world == "truth" else
            float(t[int(np.argmax(d["running"]))] if d["running"].any() else t[0]),
            "obstacle": None if obstacle is None else
            {"x_m": obstacle[0], "height_m": obstacle[1]},
            "reflexes": {LEGS[leg]: intervals[leg] for leg in range(4)},
            "reflex_start_events": {LEGS[leg]: [ts for ts, lg in d["rfx_events"] if lg == leg]
                                    for leg in range(4)},
            "panels": {}}
    for leg in legs:
        on = d["rfx"][:, leg]
        # the X-Z path: from a cycle before the leg's first reflex to two after its last
        inside = reflex_intervals(t[w], on[w])
        if inside:
            xz = (t >= max(window[0], inside[0][0] - 0.6)) & (t <= min(window[1], inside[-1][1] + 1.2))
        else:
            xz = w
        data["panels"][LEGS[leg]] = {
            "time": {"t_s": t[w], "ref_z_m": ref[w, leg, 2], "actual_z_m": act[w, leg, 2],
                     "reflex_z_m": d["rfx_off"][w, leg, 2], "reflex_active": on[w]},
            "xz": {"t_s": t[xz], "ref_x_m": ref[xz, leg, 0], "ref_z_m": ref[xz, leg, 2],
                   "actual_x_m": act[xz, leg, 0], "actual_z_m": act[xz, leg, 2],
                   "reflex_active": on[xz]}}
    plot(data, a.out)
    if a.data:
        with open(a.data, "w") as fh:
            json.dump(_jsonable(data), fh)
    fired = ", ".join(f"{LEGS[leg]} x{len(intervals[leg])}" for leg in range(4) if intervals[leg])
    print(f"{a.out}: legs {' '.join(data['legs'])}, world from {world}, "
          f"{window[0]:.2f}-{window[1]:.2f} s; reflexes: {fired or 'none'}")
    return 0


def _jsonable(x):
    np = _np()
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return [None if isinstance(v, float) and not math.isfinite(v) else v for v in x.tolist()]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def plot(data, out):
    np = _np()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    legs = data["legs"]
    n = len(legs)
    fig = plt.figure(figsize=(13, 1.0 + 2.75 * max(n, 2)))
    gs = fig.add_gridspec(max(n, 2), 2, width_ratios=[1.6, 1])
    ob = data["obstacle"]
    for i, leg in enumerate(legs):
        p = data["panels"][leg]["time"]
        t = p["t_s"]
        ax = fig.add_subplot(gs[i, 0] if n > 1 else gs[:, 0])
        ax.plot(t, p["ref_z_m"], "r", lw=1.2, label="reference")
        ax.plot(t, p["actual_z_m"], "b", lw=1.2, label="actual")
        ax.plot(t, p["reflex_z_m"] + RFX_PLOT_OFFSET_M, "k", lw=1.0,
                label="reflex (offset %.2f m)" % RFX_PLOT_OFFSET_M)
        lo, hi = ax.get_ylim()
        lo, hi = min(lo, -0.08), max(hi, 0.35)
        ax.fill_between(t, lo, hi, where=p["reflex_active"], color="0.8", step="mid",
                        label="reflex active")
        if ob is not None:
            ax.axhline(ob["height_m"], color="g", ls=":", lw=0.8, label="platform top")
        ax.set_ylim(lo, hi)
        ax.set_xlim(t[0], t[-1])
        ax.set_ylabel(leg + " foot Z [m]")
        ax.grid(alpha=0.3)
        if i == 0:
            ax.legend(loc="upper left", fontsize=8, ncol=3)
        if i == n - 1:
            ax.set_xlabel("time [s]")

        q = data["panels"][leg]["xz"]
        ax = fig.add_subplot(gs[i, 1] if n > 1 else gs[:, 1])
        on = q["reflex_active"]
        if on.any():  # NaN outside the reflex: each reflex its own band, no joining lines
            for x, z, lab in (("actual_x_m", "actual_z_m", "reflex active"),
                              ("ref_x_m", "ref_z_m", None)):
                ax.plot(np.where(on, q[x], np.nan), np.where(on, q[z], np.nan), color="0.75",
                        lw=7, solid_capstyle="round", label=lab)
        ax.plot(q["ref_x_m"], q["ref_z_m"], "r", lw=1.0, label=leg + " reference")
        ax.plot(q["actual_x_m"], q["actual_z_m"], "b", lw=1.0, label=leg + " actual")
        xs = [v for v in list(q["actual_x_m"]) + list(q["ref_x_m"]) if v == v]
        x0, x1 = (min(xs) - 0.03, max(xs) + 0.03) if xs else (0, 1)
        if ob is not None:
            ax.fill([ob["x_m"], x1 + 1, x1 + 1, ob["x_m"]], [0, 0, ob["height_m"], ob["height_m"]],
                    color="0.6", alpha=0.6, label="platform")
        ax.set_xlim(x0, x1)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("world X [m]")
        ax.set_ylabel("world Z [m]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", fontsize=8)
    frame = "simulator's world" if data["world"] == "truth" else "leg odometry from %.2f s" % data["odometry_origin_s"]
    fig.suptitle("Step-up with the elevator reflex (cf. Focchi et al., Fig. 4)\n%s; X-Z: %s"
                 % (data["log"].rsplit("/", 1)[-1], frame), fontsize=11)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
