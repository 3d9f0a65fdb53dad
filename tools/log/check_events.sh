#!/usr/bin/env bash
# hyq-log events. From a hyq-trial log (--json: one object per event): the REFLEX_START events,
# per leg, are the reflexes the trial's JSON counts; touchdown/lift-off are hidden by default
# and --all shows exactly the hidden ones (the counts on stderr); the log has the simulator's
# truth, so each reflex is graded (hyq-grade: "truth") and the last line is the summary, which
# grades every reflex; a bad --kind is refused (exit 2, the kind named). Live over UDP multicast (a private port): a C publisher
# (lcm-samples, Debian's liblcm) and a Python one (reflex and fault events) are received by a
# listener given --lcm URL (--json: the fields checked) and by one given only LCM_DEFAULT_URL
# (the table: its exact lines, the display format).
. "$(dirname "$0")/../../tests/lib/check.sh"
out=$tmp
PY3=/usr/bin/python3
"$BIN/hyq-trial" --seed 5 --duration 6 --quiet --log "$out/t.lcmlog" > "$out/trial.json" ||
  fail "hyq-trial failed"
"$BIN/hyq-log" events "$out/t.lcmlog" --json --kind REFLEX_START > "$out/rfx" 2>/dev/null || fail "events failed"
"$BIN/hyq-log" events "$out/t.lcmlog" --json > "$out/default" 2> "$out/default.err" || fail "events failed"
"$BIN/hyq-log" events "$out/t.lcmlog" --json --all > "$out/all" 2>/dev/null || fail "events --all failed"
"$BIN/hyq-log" events "$out/t.lcmlog" --json --kind touchdown,LIFTOFF > "$out/tdlo" 2>/dev/null ||
  fail "events --kind touchdown,LIFTOFF failed"
"$PY3" - "$out" <<'PY' || bad "the events of the log (above)"
import json, os, sys
d = sys.argv[1]
lines = {n: [json.loads(l) for l in open(os.path.join(d, n))] for n in ("rfx", "default", "all", "tdlo")}
# the events, and after them the grading against the simulator's truth (hyq-grade: the log has
# HYQ_SIM_TRUTH), one {"truth": summary} line
ev = {n: [x for x in v if "truth" not in x or "kind" in x] for n, v in lines.items()}
truth = {n: [x["truth"] for x in v if "truth" in x and "kind" not in x] for n, v in lines.items()}
trial = json.load(open(os.path.join(d, "trial.json")))
summary = json.loads(open(os.path.join(d, "default.err")).read().splitlines()[-1])
legs = ["LF", "RF", "LH", "RH"]
per_leg = [sum(1 for e in ev["rfx"] if e["leg"] == l) for l in legs]
fail = []
print(f"reflex starts: trial {trial['reflex_triggers']} {trial['reflex_per_leg']}, hyq-log "
      f"{len(ev['rfx'])} {per_leg}")
if trial["reflex_triggers"] == 0:
    fail.append("the trial had no reflex to look for")
if any(e["kind"] != "REFLEX_START" for e in ev["rfx"]):
    fail.append("--kind REFLEX_START shows other kinds")
if len(ev["rfx"]) != trial["reflex_triggers"] or per_leg != trial["reflex_per_leg"]:
    fail.append("reflex events differ from the trial's count")
t = truth["rfx"][0] if len(truth["rfx"]) == 1 and lines["rfx"][-1].get("truth") is not None else None
print(f"against the truth: {t and (t['reflex_true'], t['reflex_false'])} (true, false)")
if t is None or t["reflex_true"] + t["reflex_false"] != trial["reflex_triggers"] or \
        any("truth" not in e for e in ev["rfx"]):
    fail.append("no truth summary as the last line, or it does not grade every reflex")
tdlo = ("TOUCHDOWN", "LIFTOFF")
n_def, n_all, n_tdlo = len(ev["default"]), len(ev["all"]), len(ev["tdlo"])
print(f"default {n_def} events, {summary['hidden']} hidden; --all {n_all}; touchdown+lift-off {n_tdlo}")
if any(e["kind"] in tdlo for e in ev["default"]):
    fail.append("touchdown/lift-off shown by default")
if any(e["kind"] not in tdlo for e in ev["tdlo"]):
    fail.append("--kind touchdown,LIFTOFF shows other kinds")
if not (n_tdlo > 0 and summary["hidden"] == n_tdlo and summary["shown"] == n_def and n_all == n_def + n_tdlo):
    fail.append("hidden/--all counts do not add up")
for f in fail:
    print("FAIL: " + f)
sys.exit(1 if fail else 0)
PY
rc=0; "$BIN/hyq-log" events "$out/t.lcmlog" --kind REFLEX_BEGIN > /dev/null 2> "$out/bad" || rc=$?
[[ $rc == 2 ]] && grep -q "REFLEX_BEGIN" "$out/bad" || bad "bad --kind: exit $rc, $(cat "$out/bad")"

# live
py=build/venv/bin/python
if ! "$py" -c "import lcm" 2>/dev/null; then
  echo "SKIP (live part): the lcm Python package is missing in build/venv (tools/deps.sh installs it)"
  (( failed == 0 )) && exit 77 || exit 1
fi
port=$((20000 + RANDOM % 20000)); url="udpm://239.255.76.67:$port?ttl=0"
"$BIN/hyq-log" events --json --lcm "$url" --count 7 --timeout 15 > "$out/live1" 2> "$out/live1.err" &
pids+=($!)
LCM_DEFAULT_URL=$url "$BIN/hyq-log" events --count 7 --timeout 15 > "$out/live2" 2> "$out/live2.err" &
pids+=($!)
for _ in $(seq 100); do
  grep -q listening "$out/live1.err" && grep -q listening "$out/live2.err" && break; sleep 0.1
done
if grep -q "cannot open LCM" "$out/live1.err"; then
  cat "$out/live1.err"; echo "SKIP (live part): LCM multicast unavailable here"
  (( failed == 0 )) && exit 77 || exit 1
fi
"$HELPERS/lcm-samples" "$url" 7 5 > /dev/null || bad "lcm-samples failed"
PYTHONPATH=build/python "$py" - "$url" <<'PY' || bad "Python publisher failed"
import sys, lcm
from hyq import event_t
lc = lcm.LCM(sys.argv[1])
for kind, leg, code, text in ((event_t.KIND_REFLEX_START, 1, 0, b"RF reflex: live"),
                              (event_t.KIND_FAULT, 0, 5, b"LF board fault")):
    e = event_t()
    e.utime, e.kind, e.leg, e.joint, e.code = 2_500_000, kind, leg, -1, code
    e.value = [0.5236, -2.0, 0.15, 40.0]
    e.text = text.ljust(96, b"\0")
    lc.publish("HYQ_EVENT", e.encode())
PY
for p in "${pids[@]}"; do wait "$p"; done; pids=()
cat "$out/live1" "$out/live2"
"$PY3" - "$out/live1" <<'PY' || { bad "live1 (--lcm, --json): expected 5 INFO 'sample 7000', the reflex and the fault"; cat "$out/live1.err"; }
import json, sys
ev = [json.loads(l) for l in open(sys.argv[1])]
info = [e for e in ev if e["kind"] == "INFO" and e["text"].endswith("sample 7000")]
rfx = [e for e in ev if e["kind"] == "REFLEX_START"]
flt = [e for e in ev if e["kind"] == "FAULT"]
close = lambda a, b: all(abs(x - y) < 1e-6 * max(1.0, abs(y)) for x, y in zip(a, b))
ok = (len(ev) == 7 and len(info) == 5 and len(rfx) == 1 and len(flt) == 1
      and rfx[0]["leg"] == "RF" and rfx[0]["utime"] == 2_500_000 and rfx[0]["text"] == "RF reflex: live"
      and close(rfx[0]["value"], [0.5236, -2.0, 0.15, 40.0])
      and flt[0]["leg"] == "LF" and flt[0]["code"] == 5 and flt[0]["text"] == "LF board fault")
sys.exit(0 if ok else 1)
PY
# the table as a user sees it (the display format is the contract here)
n_info=$(grep -c ' INFO  .*sample 7000$' "$out/live2")
grep -q '^     2.500 \* RF  REFLEX_START alpha 30.0 deg, beta -114.6 deg, t_rfx 0.150 s, |F| 40.0 N  | RF reflex: live$' "$out/live2" &&
  grep -q '^     2.500 ! LF  FAULT  .*code 0x5  | LF board fault$' "$out/live2" && [ "$n_info" -eq 5 ] ||
  { bad "live2 (LCM_DEFAULT_URL, the table): expected 5 INFO 'sample 7000', the reflex and the fault lines"; cat "$out/live2.err"; }
check_done
