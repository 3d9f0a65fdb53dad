#!/usr/bin/env bash
# Behaviour baseline for refactors of the controller: runs hyq-trial for seeds 1-20 at the 8 cm
# protocol (8 cm platform, Hs 7 cm) and at the defaults (11 cm, Hs 9 cm), plus the 60 s flat
# trot of check_flat.sh, and writes one JSON line per run (without "wall_time_s", the only
# field that depends on the machine) and the sha256 of the run's --trace CSV (every leg's
# reference, measurement and reflex state at each logged tick, so a change that leaves the
# summary alone is still seen).
#   baseline.sh record DIR    record the current results into DIR
#   baseline.sh compare DIR   rerun and diff against DIR: exit 0 if bit-identical, 1 if not
# Takes about 40 s (41 trials). Not in INTEG_CHECKS: it compares against a recording made
# before a change, which `make test` does not have.
set -u
cd "$(dirname "$0")/../.." || exit 2
TRIAL=${BIN:-${O:-build}/bin}/hyq-trial
mode=${1:-}; dir=${2:-}
[[ ($mode == record || $mode == compare) && -n $dir ]] || {
  echo "usage: $0 record|compare DIR" >&2; exit 2; }
[[ -x $TRIAL ]] || { echo "$TRIAL not built" >&2; exit 2; }

run() { # run NAME OPTIONS...: one JSON line, wall time dropped, then the trace's sha256
  local name=$1; shift
  ${RUN:-} "$TRIAL" --quiet --trace "$tmp/$name.csv" "$@" | tail -n 1 |
    python3 -c 'import json,sys; d=json.loads(sys.stdin.read()); d.pop("wall_time_s",None); print(json.dumps(d, sort_keys=True))'
  sha256sum < "$tmp/$name.csv" | cut -d' ' -f1
  rm -f "$tmp/$name.csv"
}
collect() { # collect OUTDIR
  local out=$1 seed
  mkdir -p "$out"
  for seed in $(seq 1 20); do
    run "step8-$seed" --obstacle-height 0.08 --step-height 0.07 --seed "$seed" > "$out/step8-$seed.json"
    run "step11-$seed" --seed "$seed" > "$out/step11-$seed.json"
  done
  run flat --obstacle-height 0 --duration 60 --seed 7 > "$out/flat.json"
}

tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
if [[ $mode == record ]]; then
  collect "$dir"; echo "recorded $(ls "$dir" | wc -l) runs into $dir"; exit 0
fi
collect "$tmp/now"
if diff -r "$dir" "$tmp/now"; then
  echo "baseline: $(ls "$dir" | wc -l) runs bit-identical to $dir"; exit 0
fi
echo "baseline: DIFFERS from $dir (diff above)"; exit 1
