#!/usr/bin/env bash
# hyq-log view and video on a short hyq-trial log (the demo's seed: the RF reflex at ~3.17 s).
# In headless Chromium (tools/log/viewer/check.cjs) the page is opened, stepped to just after
# the first reflex (its time from hyq-log events) and screenshot with and without the robot.
# Checked: no console error or exception; the feet the page draws (its kinematics, from the
# joint angles and the trunk pose) are the simulator's foot_pos_m (read apart, hyq-log export)
# within 2 mm at every 5th frame; the robot is drawn (pixels in its screen box differ from
# the same view without it, the trunk's blue and the reflex leg's red are there, the picture
# is not blank); play/pause and the slider move it; the page's reflexes are the log's; the
# platform is the trial's. A log without HYQ_SIM_TRUTH (a robot log) gives a page that says
# so, poses the trunk from the IMU and draws the legs the same relative to the trunk (within
# 5 mm). The video: ffprobe finds H.264 at >= 25 fps lasting the log's time within 5 %; a GIF
# of a window is a GIF of that length. About 30 s on 2 busy cores.
. "$(dirname "$0")/../../tests/lib/check.sh"
out=$tmp
helper=$HELPERS/lcmlog-tool
need_cmd "tools/deps.sh video" node chromium ffmpeg ffprobe
need_py "Debian: python3-numpy python3-pil" /usr/bin/python3 numpy PIL
[[ -f build/viewer/viewer.js && -d build/viewer/node_modules/playwright-core ]] ||
  fail "build/viewer is not built (make viewer)"
export NODE_PATH=$PWD/build/viewer/node_modules

"$BIN/hyq-trial" --seed 6 --duration 5 --quiet --log "$out/t.lcmlog" > "$out/trial.json" ||
  fail "hyq-trial failed"
"$helper" drop "$out/t.lcmlog" "$out/robot.lcmlog" HYQ_SIM_TRUTH 0-999999999 > /dev/null ||
  fail "lcmlog-tool drop failed"
"$BIN/hyq-log" events "$out/t.lcmlog" --json --kind REFLEX_START > "$out/reflex.jsonl" 2>/dev/null
t_rfx=$(json_get "$(head -n 1 "$out/reflex.jsonl")" 'd["t_s"]' 2>/dev/null)
[[ -n $t_rfx ]] || fail "the trial's log has no reflex"
t_at=$(awk -v t="$t_rfx" 'BEGIN {printf "%.3f", t + 0.02}')
"$BIN/hyq-log" export "$out/t.lcmlog" --format csv --out "$out/csv" > /dev/null 2>&1 &&
  "$BIN/hyq-log" stats --json "$out/t.lcmlog" > "$out/stats.json" ||
  fail "hyq-log export/stats failed"
mkdir -p "$out/sim" "$out/robot"
"$BIN/hyq-log" view "$out/t.lcmlog" --out "$out/sim" --trial "$out/trial.json" &&
  "$BIN/hyq-log" view "$out/robot.lcmlog" --out "$out/robot" 2>&1 ||
  fail "hyq-log view failed"
for w in sim robot; do
  run_timeout 90 node tools/log/viewer/check.cjs --page "$out/$w/index.html" --at "$t_at" \
    --out "$out/$w" --step 5 --profile "$out/profile-$w" || fail "check.cjs ($w)"
done
run_timeout 120 "$BIN/hyq-log" video "$out/t.lcmlog" --out "$out/v.mp4" --size 640x360 &&
  run_timeout 60 "$BIN/hyq-log" video "$out/t.lcmlog" --out "$out/v.gif" --window 3:4 \
    --size 320x180 || fail "hyq-log video failed"
for v in mp4 gif; do
  ffprobe -v error -select_streams v:0 -show_entries stream=codec_name,avg_frame_rate,nb_frames \
    -show_entries format=duration -of json "$out/v.$v" > "$out/probe-$v.json" ||
    fail "ffprobe cannot read the $v"
done

/usr/bin/python3 - "$out" "$t_rfx" <<'PY'
import csv, json, os, sys
import numpy as np
from PIL import Image
d, t_rfx = sys.argv[1], float(sys.argv[2])
fail = []
trial = json.loads(open(os.path.join(d, "trial.json")).read().splitlines()[-1])
stats = json.load(open(os.path.join(d, "stats.json")))
st = next(c for c in stats["channels"] if c["channel"] == "HYQ_STATE")
log_s = st["last_s"] - st["first_s"]
with open(os.path.join(d, "csv", "HYQ_SIM_TRUTH.csv")) as fh:
    rows = list(csv.DictReader(fh))
tt = np.array([int(r["utime"]) for r in rows]) / 1e6
legs = ["LF", "RF", "LH", "RH"]
foot = np.array([[[float(r[f"foot_pos_m_{l}_{a}"]) for a in "xyz"] for l in legs] for r in rows])
trunk = np.array([[float(r[f"trunk_pos_m_{a}"]) for a in "xyz"] for r in rows])
quat = np.array([[float(r[f"trunk_quat_wxyz_{a}"]) for a in "wxyz"] for r in rows])

def rot(q):  # world <- trunk of a unit quaternion (w, x, y, z)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])

def truth_at(t):  # the truth sample the frame at t holds: the last at or before t
    return max(0, int(np.searchsorted(tt, t + 1e-9, side="right")) - 1)

def robot_drawn(w, pg, rfx_red):
    a = np.asarray(Image.open(os.path.join(d, w, "robot.png")).convert("RGB")).astype(int)
    b = np.asarray(Image.open(os.path.join(d, w, "norobot.png")).convert("RGB")).astype(int)
    H, W, _ = a.shape
    bx = pg["box"]
    x0, x1 = max(0, int(bx["x0"])), min(W, int(np.ceil(bx["x1"])))
    y0, y1 = max(0, int(bx["y0"])), min(H, int(np.ceil(bx["y1"])))
    if x1 - x0 < 40 or y1 - y0 < 40:
        return [f"{w}: the robot's screen box {bx} is not on the screen"]
    diff = np.abs(a - b).sum(axis=2) > 60
    ra, inside = a[y0:y1, x0:x1], diff[y0:y1, x0:x1].mean()
    blue = ((ra[:, :, 2] > ra[:, :, 0] + 30) & (ra[:, :, 2] > 60)).mean()
    red = ((ra[:, :, 0] > 140) & (ra[:, :, 1] < 70) & (ra[:, :, 2] < 80)).mean()
    grey_a = a.mean(axis=2)
    print(f"  {w}: robot box {x1 - x0}x{y1 - y0} px; there {inside:.0%} of the pixels differ "
          f"without the robot (elsewhere {(diff.sum() - diff[y0:y1, x0:x1].sum()) / max(1, diff.size - diff[y0:y1, x0:x1].size):.1%}); "
          f"trunk blue {blue:.1%}, reflex red {red:.2%}; picture std {grey_a.std():.1f}, box std "
          f"{ra.mean(axis=2).std():.1f}")
    f = []
    if inside < 0.15:
        f.append(f"{w}: only {inside:.0%} of the robot's box changes without the robot")
    if diff[y0:y1, x0:x1].sum() < 0.6 * diff.sum():
        f.append(f"{w}: most of what the robot changes is outside its screen box")
    if blue < 0.05:
        f.append(f"{w}: no trunk blue in the robot's box")
    if rfx_red and red < 0.003:
        f.append(f"{w}: no reflex red on the leg at the reflex")
    if grey_a.std() < 10 or ra.mean(axis=2).std() < 10:
        f.append(f"{w}: the picture is blank")
    return f

for w in ("sim", "robot"):
    pg = json.load(open(os.path.join(d, w, "page.json")))
    if pg["errors"]:
        fail.append(f"{w}: the page logged errors: {pg['errors'][:5]}")
        continue
    info = pg["info"]
    print(f"  {w}: {info['n']} frames, {info['t0']:.3f}-{info['t1']:.3f} s, source {info['source']}; "
          f"seek {t_rfx + 0.02:.3f} s -> frame {pg['seek']['frame']}")
    # feet as drawn vs the simulator's
    errs = []
    for fr in pg["feet"]:
        i = truth_at(fr["t"])
        pf = np.array(fr["feet"])
        if w == "sim":
            errs.append(np.abs(pf - foot[i]).max())
        else:  # trunk from the IMU at a fixed height: the feet relative to the trunk
            h = info["fixed_height_m"]
            errs.append(np.abs((pf - [0, 0, h]) - (foot[i] - trunk[i])).max())
    errs = np.array(errs)
    print(f"  {w}: feet vs HYQ_SIM_TRUTH foot_pos_m over {len(errs)} frames: max "
          f"{errs.max() * 1e3:.2f} mm, median {np.median(errs) * 1e3:.2f} mm")
    lim = 0.002 if w == "sim" else 0.005
    if len(errs) < 50 or errs.max() > lim:
        fail.append(f"{w}: the page's feet are {errs.max() * 1e3:.1f} mm from the truth "
                    f"(limit {lim * 1e3:.0f} mm, {len(errs)} frames)")
    # reflexes: the log's, on the leg at the seek time
    n_rfx = sum(trial["reflex_per_leg"])
    starts = [r[1] for r in info["reflexes"]]
    if len(starts) != n_rfx or abs(starts[0] - t_rfx) > 0.0015:
        fail.append(f"{w}: the page's reflexes {info['reflexes']} are not the log's "
                    f"({n_rfx}, first at {t_rfx})")
    if "REFLEX_START" not in pg["events_text"]:
        fail.append(f"{w}: the event panel does not show the reflex: {pg['events_text']!r}")
    fail += robot_drawn(w, pg, True)
    c = pg["controls"]
    if not (c["after"]["t"] > c["before"]["t"] + 0.05 and not c["after"]["playing"]
            and c["slider"]["frame"] == (info["n"] - 1) // 2):
        fail.append(f"{w}: play/pause or the slider do nothing: {c}")
    if w == "sim":
        p = info["platform"]
        if (p is None or abs(p["height_m"] - trial["obstacle_height_m"]) > 1e-6 or
                abs(p["x_m"] - trial["obstacle_x_m"]) > 1e-6):
            fail.append(f"sim: the page's platform {p} is not the trial's")
        if abs(info["t1"] - info["t0"] - log_s) > 0.011:
            fail.append(f"sim: the page spans {info['t1'] - info['t0']:.3f} s, the log {log_s:.3f} s")
    else:
        if info["source"] != "imu" or "no HYQ_SIM_TRUTH" not in pg["notice"]:
            fail.append(f"robot: the page does not say it lacks the truth: {pg['notice']!r}")
        if not 0.4 < info["fixed_height_m"] < 0.8:
            fail.append(f"robot: fixed trunk height {info['fixed_height_m']} m")

for v in ("mp4", "gif"):
    pr = json.load(open(os.path.join(d, f"probe-{v}.json")))
    s = pr["streams"][0]
    num, den = (int(x) for x in s["avg_frame_rate"].split("/"))
    fps = num / den if den else 0
    dur = float(pr["format"]["duration"])
    want = log_s if v == "mp4" else 1.0
    print(f"  {v}: {s['codec_name']}, {fps:g} fps, {s.get('nb_frames', '?')} frames, {dur:.3f} s "
          f"(the {'log' if v == 'mp4' else 'window'}: {want:.3f} s)")
    if s["codec_name"] != ("h264" if v == "mp4" else "gif") or abs(dur - want) > 0.05 * want:
        fail.append(f"{v}: {s['codec_name']}, {dur:.3f} s for {want:.3f} s")
    if v == "mp4" and fps < 25:
        fail.append(f"mp4: {fps} fps")
for f in fail:
    print("FAIL:", f)
sys.exit(1 if fail else 0)
PY
