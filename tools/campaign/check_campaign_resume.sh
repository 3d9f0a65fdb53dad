#!/usr/bin/env bash
# Resume: a campaign of 16 trials is stopped four times on the way (SIGTERM to the local engine,
# SIGTERM to the parallel engine, SIGKILL to the whole process group, and a torn last line as a
# kill in the middle of a write would leave) and restarted each time; in the end every trial
# of the spec is in results.jsonl exactly once, each restart ran only what was missing, and no
# trial process is left behind. About 20 s.
. "$(dirname "$0")/../../tests/lib/check.sh"
. "$(dirname "$0")/campaign_lib.sh"
# Two of the stops are of the parallel engine; without GNU parallel, of the local one.
par=parallel
command -v parallel > /dev/null || { par=local; echo "(GNU parallel not installed: local engine throughout)"; }
cat > "$TMP/spec.json" <<'JSON'
{"trial": {"duration": 2, "obstacle-height": 0},
 "grid": {"speed": [0.05, 0.1, 0.15, 0.2]},
 "seeds": [11, 12, 13, 14]}
JSON
out=$TMP/out
lines() { [[ -f $out/results.jsonl ]] && wc -l < "$out/results.jsonl" || echo 0; }

# stop_after N SIGNAL ENGINE: start the campaign in its own session, send SIGNAL (to the process,
# or to its whole group for KILL) once results.jsonl has N more lines than before; the exit status.
stop_after() {
  local n=$(( $(lines) + $1 )) sig=$2 engine=$3 pid st
  setsid "$CAMPAIGN" "$TMP/spec.json" --out "$out" --engine "$engine" --jobs 1 > "$TMP/run.txt" 2> "$TMP/run.err" &
  pid=$!
  for _ in $(seq 300); do (( $(lines) >= n )) && break; sleep 0.05; done
  (( $(lines) >= n )) || fail "no $1 results in 15 s"
  if [[ $sig == KILL ]]; then kill -KILL -- "-$pid"; else kill "-$sig" "$pid"; fi
  { wait "$pid"; } 2> /dev/null; st=$?
  echo "  $engine, $sig after $(lines) results: exit $st"
  return $st
}

# started_with D: the last run (its run.json, written before it ran anything) found D of the 16
# done and set out to run the rest.
started_with() {
  [[ $(json_get "@$out/run.json" '(d["planned"], d["done_before"], d["to_run"])') == "(16, $1, $((16 - $1)))" ]] ||
    { cat "$TMP/run.err"; fail "run did not resume from $1"; }
}

before=$(lines)
stop_after 3 TERM local; st=$?
[[ $st == 130 ]] || fail "SIGTERM: exit $st, not 130"
[[ $(json_get "$(tr -d '\n' < "$out/summary.json")" 'd["run"]["interrupted"]') == true ]] ||
  fail "SIGTERM: summary.json's run not marked interrupted"
none_left "SIGTERM (local)"
n1=$(lines); (( n1 >= 3 && n1 < 16 )) || fail "after SIGTERM $n1 results"

before=$n1
stop_after 3 TERM "$par"; st=$?
[[ $st == 130 ]] || fail "SIGTERM (parallel): exit $st, not 130"
started_with "$before"
none_left "SIGTERM (parallel)"
n2=$(lines); (( n2 >= n1 + 3 && n2 < 16 )) || fail "after the second stop $n2 results"

before=$n2
stop_after 3 KILL local
started_with "$before"
none_left "SIGKILL"
n3=$(lines)

# A record cut off in the middle (what a kill during a write could leave): dropped on restart.
printf '{"params": {"speed": 0.2, "seed": 99}, "res' >> "$out/results.jsonl"

"$CAMPAIGN" "$TMP/spec.json" --out "$out" --engine "$par" --jobs 2 > "$TMP/run.txt" 2> "$TMP/run.err" \
  || { cat "$TMP/run.err"; fail "the last run exited $?"; }
started_with "$n3"
[[ $(json_get "$(tr -d '\n' < "$out/summary.json")" 'd["run"]["ran"]') == $((16 - n3)) ]] ||
  fail "the last run did not run exactly the $((16 - n3)) missing trials"
none_left "the last run"

"$PY" - "$out/results.jsonl" <<'PY' || exit 1
import itertools, json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
keys = [json.dumps(r["params"], sort_keys=True) for r in rows]
want = {json.dumps({"duration": 2.0, "obstacle-height": 0.0, "speed": v, "seed": s}, sort_keys=True)
        for v, s in itertools.product([0.05, 0.1, 0.15, 0.2], [11, 12, 13, 14])}
assert len(keys) == len(set(keys)), f"{len(keys) - len(set(keys))} duplicates"
assert set(keys) == want, f"missing {len(want - set(keys))}, extra {len(set(keys) - want)}"
assert all("result" in r for r in rows), "a stopped trial was recorded as an error"
print("16 trials, each once: ok")
PY
# Once more: nothing left to run.
"$CAMPAIGN" "$TMP/spec.json" --out "$out" > "$TMP/run.txt" 2> "$TMP/run.err" || fail "the no-op run exited $?"
started_with 16
[[ $(lines) == 16 ]] || fail "the no-op run changed results.jsonl"
echo "resume: ok"
