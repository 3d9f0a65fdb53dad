#!/usr/bin/env bash
# make demo: the paper's experiment (trot 0.1 m/s, Hs 9 cm, 1.7 Hz, 11 cm platform, r_max 13 cm,
# theta0 135 deg: the controller's defaults, docs/hyqctl.conf), with the LCM log, the JSON
# result, the paper's Fig. 4 drawn from the log (hyq-log fig4) and the run's 3D replay page
# (hyq-log view: index.html) in $O/demo/; with VIDEO=1 also its video (hyq-log video: demo.mp4).
set -eu
O=${O:-build}
BIN=${BIN:-$O/bin}
OUT=$O/demo
mkdir -p "$OUT"
SEED=${SEED:-6}
"$BIN/hyq-trial" --seed "$SEED" --log "$OUT/demo.lcmlog" > "$OUT/run.txt"
tail -n 1 "$OUT/run.txt" > "$OUT/result.json"
python3 - "$OUT/result.json" "$OUT/run.txt" <<'PY'
import json, sys
d = json.loads(open(sys.argv[1]).read())
print("demo: trot %.2f m/s, Hs %.3f m, %.2f Hz onto a %.3f m platform (seed %d)" % (
    d["speed_m_s"], d["step_height_m"], d["frequency_hz"], d["obstacle_height_m"], d["seed"]))
print("  reflex triggers per leg LF RF LH RH: %s (total %d)" % (d["reflex_per_leg"], d["reflex_triggers"]))
false = [x for x in d["reflex_list"] if not x["true"]]
print("  against the simulator's truth: %d of %d triggers true (a foot on a face or an edge in "
      "the 60 ms before)%s; %d impacts before the apex, %d missed (and %d lighter face contacts: "
      "brushes at lift-off, grazes, at the apex); touchdown latency median %s ms, p95 %s ms" % (
          d["reflex_true"], d["reflex_triggers"],
          "" if not false else ", FALSE: " + ", ".join("%s at %.3f s" % (x["leg"], x["t_s"]) for x in false),
          d["impacts"], d["impacts_missed"], d["face_brushes"] + d["face_grazes"] + d["apex_contacts"],
          d["touchdown_latency_median_ms"], d["touchdown_latency_p95_ms"]))
for line in open(sys.argv[2]):
    if "reflex:" in line or "step-up" in line or "front feet up" in line or "transition" in line:
        print("   ", line.rstrip())
print("  feet on the platform %d/4, first on the top at %s s" % (d["feet_on_platform"], d["up_time_s"]))
w = d["walk_on"]
print("  walked on: %s (the operator's trot back %.1f s after the fourth foot up, then %.1f s, "
      "%.2f m at %.3f m/s in it)" % (w["done"], (w["back_t_s"] or 0.0) - (w["up4_t_s"] or 0.0),
                                      w["duration_s"] or 0.0, w["distance_m"] or 0.0,
                                      w["speed_m_s"] or 0.0))
print("  success %s, fell %s, max |pitch| %.1f deg, max |roll| %.1f deg, %.2f m walked" % (
    d["success"], d["fell"], d["max_abs_pitch_deg"], d["max_abs_roll_deg"], d["distance_m"]))
print("  %.1f s simulated in %.1f s wall" % (d["sim_time_s"], d["wall_time_s"]))
PY
"$BIN/hyq-log" fig4 "$OUT/demo.lcmlog" --out "$OUT/fig4.png"
"$BIN/hyq-log" view "$OUT/demo.lcmlog" --out "$OUT" --trial "$OUT/result.json"
if [[ ${VIDEO:-} == 1 ]]; then
  "$BIN/hyq-log" video "$OUT/demo.lcmlog" --out "$OUT/demo.mp4" --trial "$OUT/result.json"
fi
echo "log: $OUT/demo.lcmlog (hyq-log events $OUT/demo.lcmlog; lcm-logplayer; make spy)"
echo "3D replay: $OUT/index.html (open it in a browser)$([[ ${VIDEO:-} == 1 ]] || echo "; its video: make demo VIDEO=1")"
