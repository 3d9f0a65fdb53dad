#!/usr/bin/env bash
# hyq-log fig4 from a hyq-trial log (reflexes on both front legs). Checked on the plotted data
# (--data), not on pixels: auto picks exactly the legs whose reflexes the trial's JSON counts,
# with as many reflex intervals as it counts; in each leg's X-Z path the reflex part is there
# and its reference rises (the elevator: at least 3 cm); the reflex component is zero outside
# the reflex. The odometry world (what a robot log gets) agrees with the simulator's truth
# within 5 cm in X and Z, after their offset. A leg without a reflex plots without a reflex
# part; a log without the status channel is refused.
. "$(dirname "$0")/../../tests/lib/check.sh"
out=$tmp
helper=$HELPERS/lcmlog-tool
need_py "Debian: python3-numpy python3-matplotlib" /usr/bin/python3 numpy matplotlib
"$BIN/hyq-trial" --seed 5 --duration 5 --quiet --log "$out/t.lcmlog" > "$out/trial.json" ||
  fail "hyq-trial failed"
"$BIN/hyq-log" fig4 "$out/t.lcmlog" --out "$out/auto.png" --data "$out/auto.json" &&
  "$BIN/hyq-log" fig4 "$out/t.lcmlog" --out "$out/odo.png" --data "$out/odo.json" --world odometry \
    --leg LF,RF,LH || fail "fig4 failed"
"$helper" drop "$out/t.lcmlog" "$out/nostatus.lcmlog" HYQ_STATUS 0-999999999 > /dev/null
"$BIN/hyq-log" fig4 "$out/nostatus.lcmlog" --out "$out/x.png" 2> "$out/nostatus.err"; ns_rc=$?

/usr/bin/python3 - "$out" "$ns_rc" <<'PY'
import json, os, sys
import numpy as np
d, ns_rc = sys.argv[1], int(sys.argv[2])
trial = json.load(open(os.path.join(d, "trial.json")))
legs = ["LF", "RF", "LH", "RH"]
fired = [legs[i] for i, n in enumerate(trial["reflex_per_leg"]) if n > 0]
fail = []
auto = json.load(open(os.path.join(d, "auto.json")))
odo = json.load(open(os.path.join(d, "odo.json")))
print(f"  trial reflexes per leg {trial['reflex_per_leg']}; fig4 auto legs {auto['legs']}, world {auto['world']}")
if not fired:
    fail.append("the trial had no reflex")
if auto["legs"] != fired or auto["world"] != "truth" or odo["world"] != "odometry" or \
        odo["window_s"] != auto["window_s"]:
    fail.append("auto legs or the world frames are wrong")
for leg in fired:
    n_iv = len(auto["reflexes"][leg])
    if n_iv != trial["reflex_per_leg"][legs.index(leg)]:
        fail.append(f"{leg}: {n_iv} reflex intervals, the trial counted {trial['reflex_per_leg'][legs.index(leg)]}")
    for name, data in (("truth", auto), ("odometry", odo)):
        xz = data["panels"][leg]["xz"]
        on = np.array(xz["reflex_active"], bool)
        z = np.array(xz["ref_z_m"], float)
        edges = np.diff(np.concatenate(([0], on.astype(int), [0])))
        runs = list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)))
        rise = max((np.nanmax(z[s:e]) - z[s] for s, e in runs), default=0.0)
        print(f"  {leg} X-Z ({name}): {on.sum()} reflex samples in {len(runs)} runs, reference rises {rise:.3f} m")
        if on.sum() < 10 or rise < 0.03:
            fail.append(f"{leg} X-Z ({name}): no visible reflex part")
    tp = auto["panels"][leg]["time"]
    rz, ra = np.array(tp["reflex_z_m"], float), np.array(tp["reflex_active"], bool)
    if not (np.nanmax(rz[ra]) > 0.02 and np.all(np.abs(rz[~ra]) < 1e-9)):
        fail.append(f"{leg}: the reflex component is not >2 cm in the reflex and 0 outside")
    for c in "xz":
        a = np.array(auto["panels"][leg]["xz"][f"actual_{c}_m"], float)
        b = np.array(odo["panels"][leg]["xz"][f"actual_{c}_m"], float)
        err = np.nanmax(np.abs((b - a) - np.nanmedian(b - a)))
        print(f"  {leg}: odometry {c.upper()} vs truth: offset {np.nanmedian(b - a):+.3f} m, max deviation {err:.3f} m")
        if not err < 0.05:
            fail.append(f"{leg}: odometry {c.upper()} deviates {err:.3f} m from the truth")
if odo["legs"] != ["LF", "RF", "LH"] or any(odo["panels"]["LH"]["xz"]["reflex_active"]):
    fail.append("--leg LF,RF,LH: wrong legs or a reflex part for LH, which had none")
for f in ("auto.png", "odo.png"):
    p = os.path.join(d, f)
    if open(p, "rb").read(8) != b"\x89PNG\r\n\x1a\n" or os.path.getsize(p) < 20000:
        fail.append(f"{f} is not a plausible PNG")
err = open(os.path.join(d, "nostatus.err")).read()
if ns_rc != 1 or "HYQ_STATUS" not in err:
    fail.append(f"a log without HYQ_STATUS: exit {ns_rc}, {err.strip()}")
for f in fail:
    print("FAIL:", f)
sys.exit(1 if fail else 0)
PY
