#!/usr/bin/env bash
# Beyond the paper: how high a platform the blind trot steps up, with and without the ellipse
# origins following the terrain (--adapt). For each height, N seeds (default 5) with the reflex
# on, Hs 9 cm (7 cm below 9 cm platforms, as in the paper's 8 cm trial); two trials at a time.
# Prints a table of successes and the step length walked on the platform top (ground truth,
# mean of the runs that walked there), then the highest height that went N/N each way (with
# every lower height N/N too).
# Usage: heights.sh [N] [HEIGHTS_CM...]   Results: $O/heights/results.jsonl
set -u
O=${O:-build}
BIN=${BIN:-$O/bin}
N=${1:-5}
shift $(( $# > 0 ? 1 : 0 ))
HEIGHTS=${*:-4 6 8 10 11 12 13 14}
OUT=$O/heights
mkdir -p "$OUT"
: > "$OUT/results.jsonl"
for h in $HEIGHTS; do
  for adapt in off on; do
    for s in $(seq 1 "$N"); do echo "$h $adapt $s"; done
  done
done | xargs -P2 -L1 bash -c '
  h=$0 adapt=$1 seed=$2
  hs=0.09; (( h < 9 )) && hs=0.07
  line=$("'"$BIN"'/hyq-trial" --quiet --reflex on --adapt $adapt --seed $seed \
         --obstacle-height $(awk -v h=$h "BEGIN {print h / 100}") --step-height $hs | tail -n 1)
  echo "{\"h_cm\": $h, \"adapt\": \"$adapt\", \"result\": $line}"' >> "$OUT/results.jsonl"
python3 - "$OUT/results.jsonl" "$N" <<'PY'
import json, sys, collections
n = int(sys.argv[2])
rows = [json.loads(l) for l in open(sys.argv[1])]
t = collections.defaultdict(lambda: [0, 0, []])
for r in rows:
    a = t[(r["h_cm"], r["adapt"])]
    a[0] += 1; a[1] += r["result"]["success"]
    if r["result"]["platform_steps"] > 0:
        a[2].append(r["result"]["platform_step_length_m"])
hs = sorted({k[0] for k in t})
print("platform (cm)      " + "".join(f"{h:>9}" for h in hs))
for adapt in ("off", "on"):
    print(f"adapt {adapt:<3} success  " + "".join(f"{t[(h, adapt)][1]:>6}/{t[(h, adapt)][0]:<2}" for h in hs))
    print(f"  step on top (cm) " + "".join(
        f"{100 * sum(t[(h, adapt)][2]) / len(t[(h, adapt)][2]):>9.1f}" if t[(h, adapt)][2] else f"{'-':>9}" for h in hs))
for adapt in ("off", "on"):
    # the highest height that went n/n with every lower one also n/n (a lucky n/n above a
    # miss is listed apart: the margins are thin up there)
    best = None
    for h in hs:
        if t[(h, adapt)][1] == t[(h, adapt)][0] == n:
            best = h
        else:
            break
    above = [h for h in hs if best is not None and h > best and t[(h, adapt)][1] == t[(h, adapt)][0] == n]
    print(f"highest platform stepped up {n}/{n} with adapt {adapt}: " + (f"{best} cm" if best else "none")
          + (f" (also {n}/{n} above a miss: {', '.join(map(str, above))} cm)" if above else ""))
PY
