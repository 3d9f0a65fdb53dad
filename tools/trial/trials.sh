#!/usr/bin/env bash
# The paper's protocol: 5 trials at 8 cm obstacle / 7 cm step height and 5 at 11 cm / 9 cm,
# different seeds (start position, hence the CPG phase at which each foot meets the step),
# with the reflex and then without it (baseline); then 60 s of trot on flat ground.
# Progress as it runs, tables at the end; results in $O/trials/. Usage: trials.sh [N_PER_HEIGHT]
set -u
O=${O:-build}
BIN=${BIN:-$O/bin}
N=${1:-5}
OUT=$O/trials
mkdir -p "$OUT"
: > "$OUT/results.jsonl"
run() { # label reflex height step_height seed [extra options]
  local label=$1 reflex=$2 h=$3 hs=$4 seed=$5; shift 5
  local line
  line=$("$BIN/hyq-trial" --quiet --reflex "$reflex" --obstacle-height "$h" --step-height "$hs" \
         --seed "$seed" "$@" | tail -n 1)
  echo "{\"label\": \"$label\", \"result\": $line}" >> "$OUT/results.jsonl"
  python3 - "$label" "$line" <<'PY'
import json, sys
d = json.loads(sys.argv[2])
print(f"  {sys.argv[1]:<18} seed {d['seed']:>3}  {'OK  ' if d['success'] else 'FAIL'}  feet up {d['feet_on_platform']}"
      f"  reflexes {d['reflex_per_leg']}  shank {d['shank_contacts']:>3}  pitch {d['max_abs_pitch_deg']:5.1f}"
      f"  roll {d['max_abs_roll_deg']:5.1f}  {d['distance_m']:.2f} m  {d['sim_time_s']:.0f} s sim  {d['wall_time_s']:.1f} s wall", flush=True)
PY
}
for reflex in on off; do
  echo "== reflex $reflex"
  for s in $(seq 1 "$N"); do run "8cm/7cm rfx-$reflex" $reflex 0.08 0.07 $s; done
  for s in $(seq 1 "$N"); do run "11cm/9cm rfx-$reflex" $reflex 0.11 0.09 $s; done
done
echo "== flat ground, 60 s"
run "flat 60s" on 0 0.09 1 --duration 60
python3 - "$OUT/results.jsonl" <<'PY'
import json, sys, collections
rows = [json.loads(l) for l in open(sys.argv[1])]
agg = collections.OrderedDict()
for r in rows:
    a = agg.setdefault(r["label"], [0, 0, 0, 0])
    a[0] += 1; a[1] += r["result"]["success"]; a[2] += r["result"]["fell"]; a[3] += r["result"]["feet_on_platform"]
print("\n%-18s %6s %8s %6s %14s" % ("trial", "runs", "success", "falls", "mean feet up"))
for k, (n, ok, fell, feet) in agg.items():
    print("%-18s %6d %5d/%-2d %6d %14.1f" % (k, n, ok, n, fell, feet / n))
PY
