# The one library of the shell integration checks (INTEG_CHECKS, run by tools/run-checks.sh from
# the top of the tree with O, BIN, HELPERS and RUN set; exit 0 pass, 77 skip with "SKIP: why",
# anything else fail). Every check sources it first:
#   . "$(dirname "$0")/../lib/check.sh"     (or the path from its own folder)
# Domain helpers (a trial, the LCM loop, a HIL scenario, a campaign) live beside their checks,
# built on this file, with no fail/skip of their own.
#
# On source: set -u; O (build), BIN ($O/bin), HELPERS ($O/tests/helpers), RUN (empty) defaulted
# and exported; tmp: a temporary folder of this run, removed at exit; pids: background processes
# (append yours), sent SIGTERM at exit; failed=0.
#
#   ok MSG | note MSG        "ok: MSG" | "note: MSG"
#   bad MSG                  "FAIL: MSG", failed=1, the check goes on
#   fail MSG                 "FAIL: MSG", the tails of $tmp/*.log, exit 1
#   skip MSG                 "SKIP: MSG", exit 77
#   expect DESC TEST         eval TEST (a shell test): ok DESC, else bad "DESC (TEST)"
#   check_done [MSG]         exit 1 if anything was bad, else "ok: MSG" (if given), exit 0
#   need PROG...             each built, in $BIN (user programs) or $HELPERS (test helpers); else fail
#   need_cmd HINT CMD...     each on PATH, else skip "CMD missing (HINT)"
#   need_py HINT PY MOD...   the Python PY imports every module MOD, else skip (HINT)
#   on_exit CMD              run CMD (eval) at exit, before $tmp is removed
#   run_timeout SECS CMD...  $RUN CMD, killed after SECS (then KILL 5 s later); CMD's status,
#                            124 if it timed out
#   wait_grep FILE RE SECS   until the grep RE matches in FILE (0) or SECS are up (1)
#   stop SIG PID             signal PID and wait for it; its exit status in $rc
#   kv FILE KEY [PREFIX]     the value of KEY=... on the last line of FILE (that starts with
#                            "PREFIX "), empty if none
#   kv_in LINE KEY           the value of KEY=... in the string LINE
#   json_get SRC EXPR        print EXPR (Python, on the dict d) of the JSON SRC: a JSON text, or
#                            @FILE (its last line); booleans and null as JSON (true, false, null)
#   json_expect DESC SRC COND  Python COND on the dict d of SRC: ok DESC, else bad (with the JSON)
# shellcheck shell=bash
set -u
O=${O:-build}
BIN=${BIN:-$O/bin}
HELPERS=${HELPERS:-$O/tests/helpers}
RUN=${RUN:-}
export O BIN HELPERS RUN
CHECK_PY=/usr/bin/python3
[[ -x $CHECK_PY ]] || CHECK_PY=python3
check_name=$(basename "$0" .sh)
tmp=$(mktemp -d "/tmp/hyq-$check_name.XXXXXX")
pids=()
failed=0
check_at_exit=()

check_cleanup() {
  local c p
  for c in "${check_at_exit[@]}"; do eval "$c"; done
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
  wait 2>/dev/null
  rm -rf "$tmp"
}
trap check_cleanup EXIT
on_exit() { check_at_exit+=("$1"); }

ok() { echo "ok: $*"; }
note() { echo "note: $*"; }
bad() { echo "FAIL: $*"; failed=1; }
check_show_logs() {
  local f
  for f in "$tmp"/*.log; do [[ -f $f ]] && { echo "---- $(basename "$f")"; tail -n 30 "$f"; }; done
}
fail() { echo "FAIL: $*"; check_show_logs; exit 1; }
skip() { echo "SKIP: $*"; exit 77; }
expect() {
  if eval "$2"; then ok "$1"; else bad "$1 ($2)"; fi
}
check_done() {
  (( failed == 0 )) || exit 1
  [[ $# -gt 0 ]] && ok "$*"
  exit 0
}

need() {
  local p
  for p in "$@"; do [[ -x $BIN/$p || -x $HELPERS/$p ]] || fail "$p is not built ($BIN, $HELPERS)"; done
}
need_cmd() {
  local hint=$1 c; shift
  for c in "$@"; do command -v "$c" >/dev/null || skip "$c missing ($hint)"; done
}
need_py() {
  local hint=$1 py=$2 m; shift 2
  [[ -x $py ]] || command -v "$py" >/dev/null || skip "$py missing ($hint)"
  for m in "$@"; do "$py" -c "import $m" 2>/dev/null || skip "the Python module $m is missing for $py ($hint)"; done
}

run_timeout() {
  local secs=$1; shift
  # shellcheck disable=SC2086
  timeout --kill-after=5 "$secs" $RUN "$@"
}

wait_grep() {
  local i
  for (( i = 0; i < $3 * 20; i++ )); do
    grep -q -- "$2" "$1" 2>/dev/null && return 0
    sleep 0.05
  done
  return 1
}

stop() {
  kill "-$1" "$2" 2>/dev/null
  rc=0
  wait "$2" || rc=$?
}

kv_in() { tr ' ' '\n' <<<"$1" | sed -n "s/^$2=//p" | tail -n 1; }
kv() {
  local line
  if [[ $# -ge 3 ]]; then line=$(grep "^$3 " "$1" 2>/dev/null | tail -n 1)
  else line=$(tail -n 1 "$1" 2>/dev/null); fi
  kv_in "$line" "$2"
}

check_json_py='
import json, sys
src = sys.argv[1]
if src.startswith("@"):
    lines = [l for l in open(src[1:]).read().splitlines() if l.strip()]
    src = lines[-1] if lines else ""
try:
    d = json.loads(src)
except ValueError as e:
    sys.exit(f"not JSON ({e}): {src[:300]}")
'
json_get() {
  "$CHECK_PY" -c "$check_json_py"'
v = eval(sys.argv[2], {"d": d})
print(json.dumps(v) if isinstance(v, bool) or v is None or isinstance(v, (list, dict)) else v)' "$1" "$2"
}
json_expect() {
  local desc=$1
  if "$CHECK_PY" -c "$check_json_py"'
sys.exit(0 if eval(sys.argv[2], {"d": d}) else 1)' "$2" "$3"; then ok "$desc"
  else
    local shown=$2
    [[ $shown == @* ]] && shown=$(tail -n 1 "${shown#@}" 2>/dev/null)
    bad "$desc ($3; got: ${shown:0:400})"
  fi
}
