# The closed-loop trial of the checks (sourced after tests/lib/check.sh): run hyq-trial, judge its
# JSON line.
# shellcheck shell=bash
TRIAL=$BIN/hyq-trial
need_trial() {
  [[ -x $TRIAL ]] || skip "$TRIAL not built"
}
# trial_check NAME PYTHON-CONDITION OPTIONS...: runs the trial, prints the JSON, returns 1 (and
# says FAIL) if the condition (on the dict d of its JSON line) is false.
trial_check() {
  local name=$1 cond=$2; shift 2
  local line st=0
  line=$($RUN "$TRIAL" --quiet "$@" | tail -n 1) || st=$?
  (( st == 0 )) || { bad "$name: hyq-trial exit $st"; return 1; }
  echo "$name: $line"
  local before=$failed
  failed=0
  json_expect "$name" "$line" "$cond"
  local got=$failed
  (( before )) && failed=1
  return "$got"
}
# trial_same DESC JSON-A JSON-B [KEY...]: the two JSON lines are the same dict, KEYs left out
# (wall_time_s: the machine's load). Returns 1 (and says FAIL, with the keys that differ) if not.
trial_same() {
  local desc=$1 a=$2 b=$3; shift 3
  if "$CHECK_PY" - "$a" "$b" "$@" <<'PY'; then ok "$desc"; else bad "$desc"; return 1; fi
import json, sys
a, b = json.loads(sys.argv[1]), json.loads(sys.argv[2])
for k in sys.argv[3:]:
    a.pop(k, None); b.pop(k, None)
diff = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
if diff:
    print("differ: " + ", ".join(f"{k}: {a.get(k)!r} / {b.get(k)!r}" for k in diff[:8]))
sys.exit(1 if diff else 0)
PY
}
