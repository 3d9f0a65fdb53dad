#!/usr/bin/env bash
# The paper's protocol: 5 trials at 8 cm obstacle / 7 cm step height and 5 at 11 cm / 9 cm,
# different seeds (start position, hence the CPG phase at which each foot meets the step),
# with the reflex and then without it (baseline); then the regimes where the reflex decides
# (at the paper's two points the sphere foot often rolls over the corner without it): a step
# height well below the step (11 cm / 5 cm) and a faster trot (11 cm / 9 cm at 0.2 m/s); then
# 60 s of trot on flat ground.
# A line per trial on stderr as it ends ([k/N], ~time left), the table at the end, also as
# $O/trials/trials.png; every result in $O/trials/results.jsonl.
# Usage: trials.sh [SEEDS]   (or SEEDS=...; make trials SEEDS=...): a count (5, the default:
# seeds 1-5), a range (1-20) or a list (1,4,9 or 1-3,7) of the seeds for each height
set -u
O=${O:-build}
BIN=${BIN:-$O/bin}
here=$(dirname "$0")
spec=${1:-${SEEDS:-5}}
seeds=$(/usr/bin/python3 "$here/tables.py" seeds "$spec") || exit 2
n=$(wc -l <<<"$seeds")
OUT=$O/trials
mkdir -p "$OUT"
: > "$OUT/results.jsonl"
total=$(( 8 * n + 1 ))
echo "trials: $total trials (seeds $(tr '\n' ' ' <<<"$seeds")for each height, reflex on and off; 60 s flat)" >&2
run() { # label reflex height step_height seed [extra options]
  local label=$1 reflex=$2 h=$3 hs=$4 seed=$5; shift 5
  local line
  line=$("$BIN/hyq-trial" --quiet --reflex "$reflex" --obstacle-height "$h" --step-height "$hs" \
         --seed "$seed" "$@" | tail -n 1)
  echo "{\"label\": \"$label\", \"result\": ${line:-null}}"
}
{
  for reflex in on off; do
    for s in $seeds; do run "8cm/7cm rfx-$reflex" $reflex 0.08 0.07 "$s"; done
    for s in $seeds; do run "11cm/9cm rfx-$reflex" $reflex 0.11 0.09 "$s"; done
    for s in $seeds; do run "11cm/5cm rfx-$reflex" $reflex 0.11 0.05 "$s"; done
    for s in $seeds; do run "11cm/9cm@0.2 rfx-$reflex" $reflex 0.11 0.09 "$s" --speed 0.2; done
  done
  run "flat 60s" on 0 0.09 1 --duration 60
} | /usr/bin/python3 "$here/tables.py" progress --out "$OUT/results.jsonl" --total "$total"
rc=$?
/usr/bin/python3 "$here/tables.py" trials "$OUT/results.jsonl" --png "$OUT/trials.png" || rc=1
exit $rc
