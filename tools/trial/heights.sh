#!/usr/bin/env bash
# Beyond the paper: how high a platform the blind trot steps up, with and without the ellipse
# origins following the terrain (--adapt). For each height and seed one trial with the reflex
# on, Hs 9 cm (7 cm below 9 cm platforms, as in the paper's 8 cm trial); two trials at a time.
# A line per trial on stderr as it ends ([k/N], ~time left); then a table of successes and the
# step length walked on the platform top (ground truth, mean of the runs that walked there),
# the highest height stepped up in every run each way (with every lower height too), and the
# same as $O/heights/heights.png (its numbers in heights.json); every result in
# $O/heights/results.jsonl.
# Usage: heights.sh [SEEDS [HEIGHTS_CM...]]   (or SEEDS=..., HEIGHTS="..."; make heights
# SEEDS=... HEIGHTS=...). SEEDS: a count (5, the default: seeds 1-5), a range (1-20) or a list
# (1,4,9 or 1-3,7). HEIGHTS default: 4 6 8 10 11 12 13 14 (cm).
set -u
O=${O:-build}
BIN=${BIN:-$O/bin}
here=$(dirname "$0")
spec=${1:-${SEEDS:-5}}
shift $(( $# > 0 ? 1 : 0 ))
HEIGHTS=${*:-${HEIGHTS:-4 6 8 10 11 12 13 14}}
for h in $HEIGHTS; do
  [[ $h =~ ^[0-9]+$ ]] && (( h <= 40 )) || { echo "heights: '$h': expected a height in whole cm, 0-40" >&2; exit 2; }
done
seeds=$(/usr/bin/python3 "$here/tables.py" seeds "$spec") || exit 2
OUT=$O/heights
mkdir -p "$OUT"
: > "$OUT/results.jsonl"
total=$(( $(wc -w <<<"$HEIGHTS") * 2 * $(wc -l <<<"$seeds") ))
echo "heights: $total trials (platforms $HEIGHTS cm, adapt off and on, seeds $(tr '\n' ' ' <<<"$seeds"| sed 's/ $//')), two at a time" >&2
for h in $HEIGHTS; do
  for adapt in off on; do
    for s in $seeds; do echo "$h $adapt $s"; done
  done
done | xargs -P2 -L1 bash -c '
  h=$0 adapt=$1 seed=$2
  hs=0.09; (( h < 9 )) && hs=0.07
  line=$("'"$BIN"'/hyq-trial" --quiet --reflex on --adapt $adapt --seed $seed \
         --obstacle-height $(awk -v h=$h "BEGIN {print h / 100}") --step-height $hs | tail -n 1)
  echo "{\"h_cm\": $h, \"adapt\": \"$adapt\", \"result\": ${line:-null}}"' |
  /usr/bin/python3 "$here/tables.py" progress --out "$OUT/results.jsonl" --total "$total"
rc=$?
/usr/bin/python3 "$here/tables.py" heights "$OUT/results.jsonl" --png "$OUT/heights.png" \
  --json "$OUT/heights.json" || rc=1
exit $rc
