#!/usr/bin/python3
"""Draws the paper's Fig. 3 from reflex-traj's CSV (the firmware's reflex module).

Left: X-Z paths of P_rfx for several r_max (t_rfx 0.5 s, theta0 150 deg).
Right: r and theta over time for t_rfx 0.5 s, r_max 0.1 m, theta0 150 deg, the retraction pulse
shaded. Usage: fig3.py --tool "CMD" --out FILE.png [--t-ret S]
"""
import argparse
import csv
import io
import shlex
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

T_RFX, THETA0, DT = 0.5, 150.0, 0.001


def traj(tool, r_max, t_ret, theta0=THETA0, t_rfx=T_RFX):
    cmd = shlex.split(tool) + [
        "--t-rfx", str(t_rfx), "--r-max", str(r_max), "--theta0", str(theta0),
        "--t-ret", str(t_ret), "--dt", str(DT), "--duration", str(2.5 * t_rfx)]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    rows = list(csv.DictReader(io.StringIO(out)))
    if not rows or list(rows[0]) != ["t", "r", "theta_deg", "x", "z"]:
        sys.exit("fig3.py: unexpected output from " + " ".join(cmd))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tool", required=True, help="command that runs reflex-traj")
    ap.add_argument("--out", required=True)
    ap.add_argument("--t-ret", type=float, default=0.05, help="pulse length (s)")
    a = ap.parse_args()

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for r_max in (0.04, 0.07, 0.10, 0.13):
        d = traj(a.tool, r_max, a.t_ret)
        ax1.plot(d["x"], d["z"], label=f"$r_{{max}}$ = {r_max:.2f} m")
        i = max(range(len(d["r"])), key=lambda k: d["r"][k])
        ax1.plot(d["x"][i], d["z"][i], "k.", ms=4)
    ax1.plot(0, 0, "ko", ms=4)
    ax1.set_xlabel("x (m)")
    ax1.set_ylabel("z (m)")
    ax1.set_title(f"Reflex path in X-Z (clockwise), $t_{{rfx}}$ = {T_RFX} s, "
                  f"$\\theta_0$ = {THETA0:.0f}°", fontsize=10)
    ax1.set_aspect("equal")
    ax1.grid(True, alpha=0.3)
    ax1.set_ylim(-0.01, 0.185)
    ax1.legend(fontsize=8, loc="upper center", ncol=2)

    d = traj(a.tool, 0.10, a.t_ret)
    ax2.axvspan(0, a.t_ret, color="0.85", label=f"pulse, $t_{{ret}}$ = {a.t_ret} s")
    ax2.plot(d["t"], d["r"], "b", label="r (m)")
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("r (m)", color="b")
    ax2.axhline(0.10, color="b", ls=":", lw=0.8)
    ax2.axvline(T_RFX, color="k", ls="--", lw=0.8, label="$t_{rfx}$")
    ax3 = ax2.twinx()
    ax3.plot(d["t"], d["theta_deg"], "r", label="θ (deg)")
    ax3.set_ylabel("θ (deg)", color="r")
    ax2.set_title(f"$t_{{rfx}}$ = {T_RFX} s, $r_{{max}}$ = 0.1 m, $\\theta_0$ = {THETA0:.0f}°",
                  fontsize=10)
    h1, l1 = ax2.get_legend_handles_labels()
    h2, l2 = ax3.get_legend_handles_labels()
    ax2.legend(h1 + h2, l1 + l2, fontsize=8, loc="upper right")
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)


if __name__ == "__main__":
    main()
