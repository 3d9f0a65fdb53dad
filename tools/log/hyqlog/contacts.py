"""hyq-log contacts: one foot around one instant, what the controller felt beside what the
simulator says happened (docs/grading.md).

Three panels over a short window, the reflex shaded grey: the foot's height (the simulator's
foot centre, the reference mapped to the world, the platform's top); the force (the controller's
estimate from the joint torques, vertical and whole, beside the simulator's contact force); and
the flags (the controller's swing and reflex; the simulator's contact with anything, with a face
or an edge, with the face itself, the shank's contact). Reflex starts, touchdowns and lift-offs
are vertical lines, the reflexes labelled true or FALSE by hyq-grade (the sim rig's grader), so a
false trigger is seen for what it is: a reflex with no face under the foot."""
import json
import struct

from . import UsageError, lcmlog
from .events import truth_grades
from .fig4 import CH_EVENT, CH_STATUS, CH_TRUTH, RFX_PLOT_OFFSET_M, _jsonable, _np
from .lcmdef import LEGS

KINDS = ("REFLEX_START", "TOUCHDOWN", "LIFTOFF")


def _events(reg, path):
    """[(t_s, leg, kind name, utime)] of the reflex starts, touchdowns and lift-offs."""
    ev_type = reg.by_name["event_t"][0]
    codes = {ev_type.consts["KIND_" + k]: k for k in KINDS}
    out = []
    with lcmlog.Reader(path) as rd:
        for e in rd:
            if e.channel != CH_EVENT:
                continue
            td, m = reg.decode(e.data)
            if td is ev_type and m["kind"] in codes and 0 <= m["leg"] < 4:
                out.append((m["utime"] / 1e6, m["leg"], codes[m["kind"]], m["utime"]))
    out.sort()
    return out


def _load(reg, path, leg, window):
    """Status and truth samples of one leg inside window (utime read before decoding)."""
    np = _np()
    st_type = reg.by_name["ctl_status_t"][0]
    tr_type = reg.by_name["sim_truth_t"][0]
    st, tr = [], []
    with lcmlog.Reader(path) as rd:
        for e in rd:
            if e.channel not in (CH_STATUS, CH_TRUTH) or len(e.data) < 16:
                continue
            t_s = struct.unpack_from(">q", e.data, 8)[0] / 1e6
            if not window[0] <= t_s <= window[1]:
                continue
            td, m = reg.decode(e.data)
            if e.channel == CH_STATUS and td is st_type:
                g = m["grf_horiz_n"][3 * leg:3 * leg + 3]
                st.append((t_s, m["foot_ref_m"][3 * leg + 2] - m["foot_meas_m"][3 * leg + 2],
                           g[2], float(np.linalg.norm(g)), m["grf_valid"][leg], m["swing"][leg],
                           m["reflex_active"][leg], m["reflex_offset_m"][3 * leg + 2],
                           m["gait_running"]))
            elif e.channel == CH_TRUTH and td is tr_type:
                f = m["foot_force_n"][3 * leg:3 * leg + 3]
                tr.append((t_s, m["foot_pos_m"][3 * leg + 2], f[2], float(np.linalg.norm(f)),
                           m["foot_contact"][leg], m["foot_face"][leg], m["foot_wall"][leg],
                           m["shank_contact"][leg], m["obstacle_height_m"]))
    if len(st) < 2:
        raise lcmlog.LogError(f"{path}: no {CH_STATUS} messages between {window[0]:.3f} and "
                              f"{window[1]:.3f} s: contacts needs the controller's status")
    if len(tr) < 2:
        raise lcmlog.LogError(f"{path}: no {CH_TRUTH} messages between {window[0]:.3f} and "
                              f"{window[1]:.3f} s: contacts needs the simulator's truth (a "
                              "hyq-trial --log or a log of hyq-sim)")
    st.sort()
    tr.sort()
    s, t = np.array(st, dtype=float), np.array(tr, dtype=float)
    # the reference in the world: the truth's foot plus the controller's tracking error
    i = np.clip(np.searchsorted(t[:, 0], s[:, 0]), 0, len(t) - 1)
    ref_z = np.where((s[:, 8] != 0) & (np.abs(t[i, 0] - s[:, 0]) <= 0.002), t[i, 1] + s[:, 1],
                     np.nan)
    return {"status": {"t_s": s[:, 0], "ref_z_m": ref_z, "est_fz_n": s[:, 2],
                       "est_f_n": s[:, 3], "est_valid": s[:, 4] != 0, "swing": s[:, 5] != 0,
                       "reflex_active": s[:, 6] != 0, "reflex_z_m": s[:, 7]},
            "truth": {"t_s": t[:, 0], "foot_z_m": t[:, 1], "fz_n": t[:, 2], "f_n": t[:, 3],
                      "contact": t[:, 4] != 0, "face": t[:, 5] != 0, "wall": t[:, 6] != 0,
                      "shank": t[:, 7] != 0},
            "obstacle_height_m": float(t[-1, 8])}


def _choose(a, evs):
    """The instant and the leg: --at and --leg as given, else the first reflex start (of --leg,
    or of any leg), else the middle of the log's events."""
    leg = None
    if a.leg:
        name = a.leg.strip().upper()
        if name not in LEGS:
            raise UsageError(f"--leg '{a.leg}': want one of {', '.join(LEGS)}")
        leg = LEGS.index(name)
    starts = [e for e in evs if e[2] == "REFLEX_START" and (leg is None or e[1] == leg)]
    if a.at is not None:
        at = a.at
        if leg is None:  # the leg of the nearest reflex start, else LF
            near = min(starts, key=lambda e: abs(e[0] - at), default=None)
            leg = near[1] if near else 0
    elif starts:
        at, leg = starts[0][0], starts[0][1]
    else:
        raise UsageError("the log has no reflex start" + (f" of {LEGS[leg]}" if leg is not None
                         else "") + ": give the instant with --at T")
    return at, leg


def run(reg, a):
    if not a.out.lower().endswith(".png"):
        raise UsageError(f"--out {a.out}: want a .png file")
    try:
        before, after = (float(x) for x in a.span.split(":"))
    except ValueError:
        raise UsageError(f"--span '{a.span}': want BEFORE:AFTER in seconds") from None
    if not (before >= 0 and after >= 0 and before + after > 0.01 and before + after <= 30):
        raise UsageError(f"--span '{a.span}': want BEFORE:AFTER >= 0, together 0.01 to 30 s")
    evs = _events(reg, a.log)
    at, leg = _choose(a, evs)
    window = (at - before, at + after)
    d = _load(reg, a.log, leg, window)
    grades = truth_grades(a.log)
    marks = grades[0] if grades else {}
    shown = []
    for t_s, lg, kind, utime in evs:
        if lg == leg and window[0] <= t_s <= window[1]:
            ok = marks.get((utime, lg, kind))
            shown.append({"t_s": t_s, "kind": kind, "truth": None if ok is None else bool(ok)})
    data = {"log": a.log, "leg": LEGS[leg], "at_s": at, "window_s": list(window),
            "graded": grades is not None, "obstacle_height_m": d["obstacle_height_m"],
            "events": shown, "status": d["status"], "truth": d["truth"]}
    plot(data, a.out)
    if a.data:
        with open(a.data, "w") as fh:
            json.dump(_jsonable(data), fh)
    rfx = [e for e in shown if e["kind"] == "REFLEX_START"]
    words = ", ".join("%.3f s %s" % (e["t_s"], {True: "true", False: "FALSE", None: "ungraded"}
                                     [e["truth"]]) for e in rfx)
    print(f"{a.out}: {LEGS[leg]} {window[0]:.3f}-{window[1]:.3f} s; reflex starts: "
          f"{words or 'none'}" + ("" if grades else " (hyq-grade not run: no verdicts)"))
    return 0


def _bar(ax, t, mask, y, colour):
    """The runs of mask as bars on row y (each sample lasts until the next)."""
    np = _np()
    a = np.concatenate(([0], mask.astype(int), [0]))
    starts, ends = np.flatnonzero(np.diff(a) == 1), np.flatnonzero(np.diff(a) == -1)
    t_end = np.append(t[1:], t[-1] + (t[-1] - t[-2] if len(t) > 1 else 0.001))
    ax.broken_barh([(t[i], t_end[j - 1] - t[i]) for i, j in zip(starts, ends)], (y - 0.35, 0.7),
                   color=colour)


def plot(data, out):
    np = _np()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s, tr = data["status"], data["truth"]
    fig, axs = plt.subplots(3, 1, figsize=(10, 8), sharex=True,
                            gridspec_kw={"height_ratios": [1.2, 1.2, 1.0]})
    ax = axs[0]
    ax.plot(tr["t_s"], tr["foot_z_m"], "b", lw=1.2, label="foot centre (simulator)")
    ax.plot(s["t_s"], s["ref_z_m"], "r", lw=1.0, label="reference")
    ax.plot(s["t_s"], s["reflex_z_m"] + RFX_PLOT_OFFSET_M, "k", lw=0.8,
            label="reflex (offset %.2f m)" % RFX_PLOT_OFFSET_M)
    if data["obstacle_height_m"] > 0:
        ax.axhline(data["obstacle_height_m"], color="g", ls=":", lw=0.9, label="platform top")
    ax.set_ylabel(data["leg"] + " foot Z [m]")
    ax.legend(loc="upper left", fontsize=8, ncol=2)
    ax = axs[1]
    est = np.where(s["est_valid"], 1.0, np.nan)
    ax.plot(tr["t_s"], tr["f_n"], "k", lw=1.2, label="|F| contact (simulator)")
    ax.plot(s["t_s"], s["est_f_n"] * est, color="tab:orange", lw=1.0, label="|F| estimate")
    ax.plot(s["t_s"], s["est_fz_n"] * est, color="tab:purple", lw=0.8, ls="--",
            label="Fz estimate")
    ax.set_ylabel("foot force [N]")
    ax.legend(loc="upper left", fontsize=8, ncol=3)
    rows = [("swing (ctl)", s["t_s"], s["swing"], "tab:blue"),
            ("reflex (ctl)", s["t_s"], s["reflex_active"], "0.4"),
            ("contact (sim)", tr["t_s"], tr["contact"], "tab:green"),
            ("face or edge (sim)", tr["t_s"], tr["face"], "tab:red"),
            ("face itself (sim)", tr["t_s"], tr["wall"], "darkred"),
            ("shank (sim)", tr["t_s"], tr["shank"], "tab:brown")]
    for k, (_, t, mask, colour) in enumerate(rows):
        _bar(axs[2], t, mask, len(rows) - 1 - k, colour)
    axs[2].set_yticks(range(len(rows)))
    axs[2].set_yticklabels([r[0] for r in reversed(rows)], fontsize=8)
    axs[2].set_ylim(-0.6, len(rows) - 0.4)
    colours = {"REFLEX_START": "r", "TOUCHDOWN": "g", "LIFTOFF": "0.5"}
    for e in data["events"]:
        for a_ in axs:
            a_.axvline(e["t_s"], color=colours[e["kind"]], lw=0.9,
                       ls="-" if e["kind"] == "REFLEX_START" else "--")
        if e["kind"] == "REFLEX_START":
            word = {True: "true", False: "FALSE", None: ""}[e["truth"]]
            axs[0].annotate("reflex " + word, (e["t_s"], 1.0), xycoords=("data", "axes fraction"),
                            xytext=(3, -12), textcoords="offset points", color="r", fontsize=9)
    for a_ in axs[:2]:
        lo, hi = a_.get_ylim()
        on = s["reflex_active"]
        a_.fill_between(s["t_s"], lo, hi, where=on, color="0.85", step="mid", zorder=0)
        a_.set_ylim(lo, hi)
        a_.grid(alpha=0.3)
    axs[2].set_xlim(data["window_s"])
    axs[2].set_xlabel("time [s]  (lines: red reflex start, green touchdown, grey lift-off)")
    fig.suptitle("%s, %s around %.3f s: what the controller felt, what the simulator says"
                 % (data["log"].rsplit("/", 1)[-1], data["leg"], data["at_s"]), fontsize=11)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
