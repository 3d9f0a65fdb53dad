#!/usr/bin/env bash
# The same small campaign (2 x 2 cells x 2 seeds) through the local engine and GNU parallel (one
# trial per job, then 3) gives the same results.jsonl (order aside); summary.json counts what
# results.jsonl holds; map.png is a PNG; a trial that fails (here: killed by --timeout) is an
# error, counted apart, exit 1, and run again with --retry-errors. About 12 s (25 s on a loaded
# machine).
. "$(dirname "$0")/../../tests/lib/check.sh"
. "$(dirname "$0")/campaign_lib.sh"
need_cmd "Debian: parallel" parallel
small_spec "$TMP/spec.json"
"$CAMPAIGN" "$TMP/spec.json" --out "$TMP/local" --engine local --jobs 2 > "$TMP/local.txt" 2> "$TMP/local.err" \
  || { cat "$TMP/local.err"; fail "local engine exit $?"; }
"$CAMPAIGN" "$TMP/spec.json" --out "$TMP/par" --engine parallel --jobs 2 > "$TMP/par.txt" 2> "$TMP/par.err" \
  || { cat "$TMP/par.err"; fail "parallel engine exit $?"; }
cat "$TMP/par.txt"
same_results "$TMP/local/results.jsonl" "$TMP/par/results.jsonl" || fail "local and parallel differ"
# Chunks of 3 trials per parallel job (3 + 3 + 2), through an ssh login file that names only
# this machine (":", no ssh): the same again.
echo ":" > "$TMP/sshlogins"
"$CAMPAIGN" "$TMP/spec.json" --out "$TMP/par3" --engine parallel --jobs 2 --chunk 3 --sshloginfile "$TMP/sshlogins" \
  > /dev/null 2> "$TMP/par3.err" \
  || { cat "$TMP/par3.err"; fail "parallel --chunk 3 exit $?"; }
same_results "$TMP/local/results.jsonl" "$TMP/par3/results.jsonl" || fail "local and parallel --chunk 3 differ"
[[ $(tail -n +2 "$TMP/par3/work/parallel.joblog" | wc -l) == 3 ]] || fail "parallel --chunk 3: not 3 jobs"
none_left "the campaigns"
json_get "$(tr -d '\n' < "$TMP/par/summary.json")" 'd["run"]["ran"] == 8 and d["run"]["wall_s"] > 0 and d["run"]["trials_per_s"] > 0' |
  grep -qx true || fail "summary.json's run: not 8 trials run with a wall time and trials/s"
grep -q '^\[8/8\] 100%' "$TMP/par.err" || fail "no progress line on stderr"

"$PY" - "$TMP/par" <<'PY' || exit 1
import json, sys
d = sys.argv[1]
rows = [json.loads(l) for l in open(f"{d}/results.jsonl")]
s = json.load(open(f"{d}/summary.json"))
ok = sum(1 for r in rows if r["result"]["success"] is True)
fails = [r for r in rows if r["result"]["success"] is not True]
assert s["planned"] == 8 and s["done"] == 8 and s["missing"] == 0 and s["error"] == 0, s
assert s["success"] == ok and s["failure"] == len(fails), (s["success"], ok)
assert 0 < ok < 8, "the small campaign should have successes and failures"
assert len(s["cells"]) == 4 and all(c["n"] == 2 for c in s["cells"]), s["cells"]
for c in s["cells"]:
    p = {k: float(v) for k, v in c["cell"].items()}
    mine = [r for r in rows if all(r["params"][k] == v for k, v in p.items())]
    assert c["success"] == sum(r["result"]["success"] is True for r in mine), c
    lo, hi = c["wilson95"]
    assert lo <= c["rate"] <= hi, c
assert sum(s["failure_classes"].values()) == len(fails)
assert all(f["class"] != "unclassified" for f in s["failures"]), s["failures"]
assert all(set(r["params"]) == {"duration", "obstacle-distance", "step-height", "obstacle-height", "speed", "seed"}
           for r in rows), rows[0]["params"]
print("summary: ok (%d/8 successes, failures %s)" % (ok, s["failure_classes"]))
PY
if "$PY" -c 'import matplotlib' 2> /dev/null; then
  [[ $(head -c 8 "$TMP/par/map.png" | od -An -tx1 | tr -d ' \n') == 89504e470d0a1a0a ]] || fail "map.png is no PNG"
fi

# Errors: every trial killed by the time limit, recorded as an error, not as a failure.
"$CAMPAIGN" "$TMP/spec.json" --out "$TMP/err" --engine parallel --jobs 2 --timeout 0.01 > "$TMP/err.txt" 2>&1
st=$?
[[ $st == 1 ]] || { cat "$TMP/err.txt"; fail "a campaign with errors exited $st, not 1"; }
"$PY" - "$TMP/err" <<'PY' || exit 1
import json, sys
s = json.load(open(f"{sys.argv[1]}/summary.json"))
assert (s["error"], s["success"], s["failure"], s["rate"]) == (8, 0, 0, None), s
assert all(e["timed_out"] is True for e in s["errors"]), s["errors"][0]
print("errors: counted apart, ok")
PY
none_left "the timed-out campaign"
# A rerun leaves the errors alone; --retry-errors runs them again and replaces them.
"$CAMPAIGN" "$TMP/spec.json" --out "$TMP/err" > /dev/null 2> "$TMP/err2.err"
run_of() { json_get "$(tr -d '\n' < "$1/summary.json")" "$2"; } # this run's record in summary.json
[[ $(run_of "$TMP/err" '(d["run"]["planned"], d["run"]["done_before"], d["run"]["to_run"], d["run"]["ran"])') == "(8, 8, 0, 0)" ]] ||
  { cat "$TMP/err2.err"; fail "errors were rerun without --retry-errors"; }
"$CAMPAIGN" "$TMP/spec.json" --out "$TMP/err" --retry-errors > /dev/null 2> "$TMP/err2.err" \
  || { cat "$TMP/err2.err"; fail "--retry-errors exit $?"; }
same_results "$TMP/local/results.jsonl" "$TMP/err/results.jsonl" || fail "--retry-errors"
echo "engines: ok"
