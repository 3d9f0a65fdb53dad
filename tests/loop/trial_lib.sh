# Helpers for the closed-loop integration checks: run hyq-trial, check its JSON line.
# shellcheck shell=bash
TRIAL=${BIN:-${O:-build}/bin}/hyq-trial
need_trial() {
  [[ -x $TRIAL ]] || { echo "SKIP: $TRIAL not built"; exit 77; }
}
# trial_check NAME PYTHON-CONDITION OPTIONS...: runs the trial, prints the JSON, exits 1 if the
# condition (on dict d) is false.
trial_check() {
  local name=$1 cond=$2; shift 2
  local line
  line=$($RUN "$TRIAL" --quiet "$@" | tail -n 1) || { echo "FAIL $name: hyq-trial exit $?"; return 1; }
  echo "$name: $line"
  python3 -c "
import json, sys
d = json.loads(sys.argv[1])
ok = bool($cond)
print('$name:', 'ok' if ok else 'FAILED: ' + sys.argv[2])
sys.exit(0 if ok else 1)" "$line" "$cond"
}
