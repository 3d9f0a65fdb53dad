#!/usr/bin/env bash
# hyq-log events. From a hyq-trial log: the REFLEX_START lines, per leg, are the reflexes the
# trial's JSON counts; touchdown/lift-off are hidden by default and --all shows exactly the
# hidden ones; a bad --kind is refused (exit 2). Live over UDP multicast (a private port): a C
# publisher (lcm-samples, Debian's liblcm) and a Python one (reflex and fault events) are
# printed, by a listener given --lcm URL and by one given only LCM_DEFAULT_URL.
set -u
out=$(mktemp -d); pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; rm -rf "$out"' EXIT
fail=0
"$BIN/hyq-trial" --seed 5 --duration 6 --quiet --log "$out/t.lcmlog" > "$out/trial.json" ||
  { echo "hyq-trial failed"; exit 1; }
read -r want per_leg < <(/usr/bin/python3 -c "import json,sys; d=json.load(open(sys.argv[1]))
print(d['reflex_triggers'], ','.join(map(str, d['reflex_per_leg'])))" "$out/trial.json")
"$BIN/hyq-log" events "$out/t.lcmlog" --kind REFLEX_START > "$out/rfx" 2>/dev/null || { echo "events failed"; exit 1; }
cat "$out/rfx"
got=$(grep -c ' \* .. *REFLEX_START ' "$out/rfx")
got_leg=$(for l in LF RF LH RH; do grep -c " \* $l  REFLEX_START " "$out/rfx"; done | paste -sd,)
echo "reflex starts: trial $want ($per_leg), hyq-log $got ($got_leg)"
[ "$want" -gt 0 ] || { echo "FAIL: the trial had no reflex to look for"; fail=1; }
[ "$got" = "$want" ] && [ "$got_leg" = "$per_leg" ] || { echo "FAIL: reflex events differ"; fail=1; }

"$BIN/hyq-log" events "$out/t.lcmlog" > "$out/default" 2> "$out/default.err"
"$BIN/hyq-log" events "$out/t.lcmlog" --all > "$out/all" 2>/dev/null
"$BIN/hyq-log" events "$out/t.lcmlog" --kind touchdown,LIFTOFF > "$out/tdlo" 2>/dev/null
hidden=$(sed -n 's/.*, \([0-9]*\) touchdown\/lift-off hidden.*/\1/p' "$out/default.err")
n_def=$(wc -l < "$out/default"); n_all=$(wc -l < "$out/all"); n_tdlo=$(wc -l < "$out/tdlo")
echo "default $n_def lines, $hidden hidden; --all $n_all; touchdown+lift-off $n_tdlo"
grep -qE 'TOUCHDOWN|LIFTOFF' "$out/default" && { echo "FAIL: touchdown/lift-off shown by default"; fail=1; }
[ "$n_tdlo" -gt 0 ] && [ "$hidden" = "$n_tdlo" ] && [ "$n_all" -eq $((n_def + n_tdlo)) ] ||
  { echo "FAIL: hidden/--all counts do not add up"; fail=1; }
"$BIN/hyq-log" events "$out/t.lcmlog" --kind REFLEX_BEGIN > /dev/null 2> "$out/bad"; rc=$?
[ $rc -eq 2 ] && grep -q "REFLEX_BEGIN" "$out/bad" || { echo "FAIL: bad --kind: exit $rc, $(cat "$out/bad")"; fail=1; }

# live
py=build/venv/bin/python
if ! "$py" -c "import lcm" 2>/dev/null; then
  echo "SKIP (live part): the lcm Python package is missing in build/venv (tools/deps.sh installs it)"
  [ $fail -eq 0 ] && exit 77 || exit 1
fi
port=$((20000 + RANDOM % 20000)); url="udpm://239.255.76.67:$port?ttl=0"
"$BIN/hyq-log" events --lcm "$url" --count 7 --timeout 15 > "$out/live1" 2> "$out/live1.err" &
pids+=($!)
LCM_DEFAULT_URL=$url "$BIN/hyq-log" events --count 7 --timeout 15 > "$out/live2" 2> "$out/live2.err" &
pids+=($!)
for _ in $(seq 100); do
  grep -q listening "$out/live1.err" && grep -q listening "$out/live2.err" && break; sleep 0.1
done
if grep -q "cannot open LCM" "$out/live1.err"; then
  cat "$out/live1.err"; echo "SKIP (live part): LCM multicast unavailable here"
  [ $fail -eq 0 ] && exit 77 || exit 1
fi
"${HELPERS:-$O/tests/helpers}/lcm-samples" "$url" 7 5 > /dev/null || { echo "FAIL: lcm-samples failed"; fail=1; }
PYTHONPATH=build/python "$py" - "$url" <<'PY' || { echo "FAIL: Python publisher failed"; fail=1; }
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
for f in live1 live2; do
  cat "$out/$f"
  n_info=$(grep -c ' INFO  .*sample 7000$' "$out/$f")
  grep -q '^     2.500 \* RF  REFLEX_START alpha 30.0 deg, beta -114.6 deg, t_rfx 0.150 s, |F| 40.0 N  | RF reflex: live$' "$out/$f" &&
    grep -q '^     2.500 ! LF  FAULT  .*code 0x5  | LF board fault$' "$out/$f" && [ "$n_info" -eq 5 ] ||
    { echo "FAIL: $f: expected 5 INFO 'sample 7000', the reflex and the fault lines"; cat "$out/$f.err"; fail=1; }
done
exit $fail
