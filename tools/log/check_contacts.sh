#!/usr/bin/env bash
# hyq-log contacts against hyq-grade and the truth it plots. A true trigger (the demo, seed 6:
# its first reflex) and a false one (the detector before issue 22, tests/loop/old_detector.conf,
# seed 48 at 0.25 m/s: a reflex while the foot still drags on the ground): by default the plot
# is of the log's first reflex, labelled as the trial's JSON graded it, and the plotted truth
# agrees (a face or an edge under the foot in the 60 ms before a true trigger, none before the
# false one); the controller's reflex flag rises at the trigger. Refused: a leg that is not one,
# a log without the truth channel, an instant with no status around it.
. "$(dirname "$0")/../../tests/lib/check.sh"
out=$tmp
need_py "Debian: python3-numpy python3-matplotlib" /usr/bin/python3 numpy matplotlib
"$BIN/hyq-trial" --seed 6 --quiet --log "$out/true.lcmlog" > "$out/true.json" ||
  fail "hyq-trial (seed 6) failed"
"$BIN/hyq-trial" --seed 48 --obstacle-height 0.11 --step-height 0.09 --speed 0.25 --quiet \
  --config tests/loop/old_detector.conf --log "$out/false.lcmlog" > "$out/false.json" ||
  fail "hyq-trial (seed 48, old detector) failed"
for k in true false; do
  "$BIN/hyq-log" contacts "$out/$k.lcmlog" --out "$out/$k.png" --data "$out/$k.data.json" ||
    fail "hyq-log contacts ($k) failed"
done
"$BIN/hyq-log" contacts "$out/true.lcmlog" --out "$out/x.png" --leg XX 2> "$out/leg.err"
leg_rc=$?
"$HELPERS/lcmlog-tool" drop "$out/true.lcmlog" "$out/notruth.lcmlog" HYQ_SIM_TRUTH 0-999999999 > /dev/null
"$BIN/hyq-log" contacts "$out/notruth.lcmlog" --out "$out/x.png" 2> "$out/notruth.err"
nt_rc=$?
"$BIN/hyq-log" contacts "$out/true.lcmlog" --out "$out/x.png" --at 500 --leg LF 2> "$out/late.err"
late_rc=$?

/usr/bin/python3 - "$out" "$leg_rc" "$nt_rc" "$late_rc" <<'PY'
import json, os, sys
import numpy as np
d = sys.argv[1]
rcs = dict(zip(("leg", "notruth", "late"), map(int, sys.argv[2:5])))
fail = []
for k, want in (("true", True), ("false", False)):
    trial = json.load(open(os.path.join(d, k + ".json")))
    data = json.load(open(os.path.join(d, k + ".data.json")))
    first = trial["reflex_list"][0] if trial["reflex_list"] else None
    starts = [e for e in data["events"] if e["kind"] == "REFLEX_START"]
    if first is None or first["true"] is not want:
        fail.append(f"{k}: the trial's first reflex is {first}, not a {k} one")
        continue
    if data["leg"] != first["leg"] or abs(data["at_s"] - first["t_s"]) > 0.0015 or not starts:
        fail.append(f"{k}: plotted {data['leg']} at {data['at_s']}, the first reflex is {first}")
        continue
    at = data["at_s"]
    mine = min(starts, key=lambda e: abs(e["t_s"] - at))
    tr, st = data["truth"], data["status"]
    tt, face = np.array(tr["t_s"]), np.array(tr["face"], bool)
    before = face[(tt >= at - 0.060) & (tt <= at + 1e-6)]
    ts, on = np.array(st["t_s"]), np.array(st["reflex_active"], bool)
    rise = ts[np.flatnonzero(on & (ts >= at - 0.002))[:1]]
    print(f"  {k}: {data['leg']} at {at:.3f} s labelled {mine['truth']}; face or edge samples "
          f"in the 60 ms before: {int(before.sum())}; reflex flag from "
          f"{rise[0] if len(rise) else None} s")
    if mine["truth"] is not want:
        fail.append(f"{k}: labelled {mine['truth']}")
    if bool(before.any()) is not want:
        fail.append(f"{k}: the plotted truth disagrees with the label")
    if not len(rise) or rise[0] > at + 0.002:
        fail.append(f"{k}: the reflex flag does not rise at the trigger")
    png = os.path.join(d, k + ".png")
    if open(png, "rb").read(8) != b"\x89PNG\r\n\x1a\n" or os.path.getsize(png) < 20000:
        fail.append(f"{k}.png is not a plausible PNG")
for name, want_rc, word in (("leg", 2, "--leg"), ("notruth", 1, "HYQ_SIM_TRUTH"),
                            ("late", 1, "HYQ_STATUS")):
    err = open(os.path.join(d, name + ".err")).read().strip()
    print(f"  {name}: exit {rcs[name]}: {err}")
    if rcs[name] != want_rc or word not in err:
        fail.append(f"{name}: exit {rcs[name]} (want {want_rc}), message without {word}")
for f in fail:
    print("FAIL:", f)
sys.exit(1 if fail else 0)
PY
