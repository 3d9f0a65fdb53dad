# hyq-campaign's checks (sourced after tests/lib/check.sh). Each check gets a private copy of
# hyq-trial in its temporary folder, so that it can tell its own trial processes from anyone
# else's (by that path) when it verifies that nothing is left running.
# shellcheck shell=bash
CAMPAIGN=$BIN/hyq-campaign
PY=/usr/bin/python3
[[ -x $CAMPAIGN && -x $BIN/hyq-trial ]] || skip "$CAMPAIGN or $BIN/hyq-trial not built"
TMP=$tmp
mkdir -p "$TMP/bin" && cp "$BIN/hyq-trial" "$TMP/bin/hyq-trial"
export HYQ_TRIAL=$TMP/bin/hyq-trial

# The small campaign of these checks: 2 x 2 cells x 2 seeds of 3 s trials (about 0.3 s each).
small_spec() {
  cat > "$1" <<'JSON'
{"name": "check: 2x2 cells x 2 seeds, 3 s trials",
 "trial": {"duration": 3, "obstacle-distance": 0.55, "step-height": 0.07},
 "grid": {"obstacle-height": [0, 0.08], "speed": [0.1, 0.2]},
 "seeds": {"from": 1, "count": 2}}
JSON
}

# same_results A B: the two results.jsonl hold the same records, in any order (the trial's
# wall_time_s, the only field that depends on the machine's load, left out).
same_results() {
  "$PY" - "$1" "$2" <<'PY'
import json, sys
def load(p):
    recs = []
    for line in open(p):
        r = json.loads(line)
        if "result" in r:
            r["result"].pop("wall_time_s", None)
        recs.append(json.dumps(r, sort_keys=True))
    return recs
a, b = load(sys.argv[1]), load(sys.argv[2])
if len(set(a)) != len(a) or len(set(b)) != len(b):
    sys.exit(f"duplicate records: {len(a) - len(set(a))} in {sys.argv[1]}, {len(b) - len(set(b))} in {sys.argv[2]}")
if sorted(a) != sorted(b):
    sys.exit(f"results differ: {len(set(a) - set(b))} only in {sys.argv[1]}, {len(set(b) - set(a))} only in {sys.argv[2]}")
print(f"same {len(a)} records")
PY
}

# own_trials: pids of this check's hyq-trial processes (its private copy).
own_trials() { pgrep -f "^$TMP/bin/hyq-trial" || true; }
# none_left: wait up to 5 s for this check's trial processes to end; fail (after killing them)
# if some are still there.
none_left() {
  local left
  for _ in $(seq 50); do left=$(own_trials); [[ -z $left ]] && return 0; sleep 0.1; done
  kill $left 2> /dev/null
  fail "trial processes left running after $1: $left"
}
