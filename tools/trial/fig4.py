#!/usr/bin/env python3
"""Fig. 4 of the paper from a hyq-trial --trace CSV: Z of the reference, of the actual foot and
the reflex component for LF and RF (reflex intervals shaded), and the X-Z path of a front foot
in world coordinates. The actual foot is the simulator's ground truth; the reference is mapped
to the world by adding the controller's tracking error (reference - measured, both from the
controller's kinematics) to it. The reflex component is drawn offset by -0.05 m.
usage: fig4.py TRACE.csv OUT.png OBSTACLE_X_M OBSTACLE_HEIGHT_M"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

trace, out, face_x, height = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
d = np.genfromtxt(trace, delimiter=",", names=True)
t = d["t_s"]
# the interesting window: from 1.5 s before the first front reflex (or touchdown on the top)
rfx = (d["LF_rfx"] > 0) | (d["RF_rfx"] > 0)
t0 = t[np.argmax(rfx)] - 1.5 if rfx.any() else t[0]
up = (d["LF_world_x"] > face_x) & (d["RF_world_x"] > face_x)
t1 = (t[np.argmax(up)] + 2.0) if up.any() else t0 + 5.0
w = (t >= t0) & (t <= t1)

fig = plt.figure(figsize=(13, 6.5))
gs = fig.add_gridspec(2, 2, width_ratios=[1.6, 1])
for i, leg in enumerate(["LF", "RF"]):
    ax = fig.add_subplot(gs[i, 0])
    ref_w = d[leg + "_world_z"] + (d[leg + "_ref_z"] - d[leg + "_meas_z"])
    ax.plot(t[w], ref_w[w], "r", lw=1.2, label="reference")
    ax.plot(t[w], d[leg + "_world_z"][w], "b", lw=1.2, label="actual")
    ax.plot(t[w], d[leg + "_rfx_z"][w] - 0.05, "k", lw=1.0, label="reflex (offset -0.05 m)")
    on = d[leg + "_rfx"] > 0
    ax.fill_between(t[w], -0.08, 0.35, where=on[w], color="0.8", step="mid", label="reflex active")
    ax.axhline(height, color="g", ls=":", lw=0.8, label="platform top")
    ax.set_ylim(-0.08, 0.35)
    ax.set_ylabel(leg + " foot Z [m]")
    ax.grid(alpha=0.3)
    if i == 0:
        ax.legend(loc="upper left", fontsize=8, ncol=3)
    else:
        ax.set_xlabel("time [s]")
ax = fig.add_subplot(gs[:, 1])
leg = "LF"
ax.plot(d[leg + "_world_x"][w], d[leg + "_world_z"][w], "b", lw=1.0, label=leg + " foot (actual)")
on = (d[leg + "_rfx"] > 0) & w
ax.plot(d[leg + "_world_x"][on], d[leg + "_world_z"][on], "r.", ms=2, label="reflex active")
ax.fill([face_x, face_x + 0.5, face_x + 0.5, face_x], [0, 0, height, height], color="0.7",
        label="platform")
ax.set_xlim(face_x - 0.25, face_x + 0.25)
ax.set_ylim(-0.02, 0.35)
ax.set_aspect("equal")
ax.set_xlabel("world X [m]")
ax.set_ylabel("world Z [m]")
ax.grid(alpha=0.3)
ax.legend(loc="upper left", fontsize=8)
fig.suptitle("Step-up with the elevator reflex (cf. Focchi et al., Fig. 4)")
fig.tight_layout()
fig.subplots_adjust(left=0.07)
fig.savefig(out, dpi=110)
print("wrote", out)
