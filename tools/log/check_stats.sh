#!/usr/bin/env bash
# hyq-log stats reports losses exactly. lcmlog-tool (liblcm's eventlog API) removes messages
# from a hyq-trial log: HYQ_STATE numbers 100-104, 300 and 2000-2049 (56, the longest run 50),
# HYQ_CMD 10 (1), HYQ_SIM_TRUTH 500-509 (10, a channel without seq: estimated from utime).
# The untouched log must report 0 lost. A log cut short is read up to the cut, and one with
# corrupt events in the middle around them, with warnings; a file that is not a log is refused.
. "$(dirname "$0")/../../tests/lib/check.sh"
out=$tmp
helper=$HELPERS/lcmlog-tool
"$BIN/hyq-trial" --seed 5 --duration 4 --quiet --log "$out/t.lcmlog" > /dev/null || fail "hyq-trial failed"
"$helper" drop "$out/t.lcmlog" "$out/a" HYQ_STATE 100-104,300,2000-2049 &&
  "$helper" drop "$out/a" "$out/b" HYQ_CMD 10 &&
  "$helper" drop "$out/b" "$out/c.lcmlog" HYQ_SIM_TRUTH 500-509 || fail "lcmlog-tool drop failed"
"$helper" count "$out/t.lcmlog" > "$out/count.orig"
"$BIN/hyq-log" stats --json "$out/t.lcmlog" > "$out/orig.json" || fail "stats failed"
"$BIN/hyq-log" stats --json "$out/c.lcmlog" > "$out/cut.json" || fail "stats failed"
"$BIN/hyq-log" stats "$out/c.lcmlog" | tee "$out/table"
size=$(stat -c %s "$out/t.lcmlog")
head -c $((size - 100)) "$out/t.lcmlog" > "$out/short.lcmlog"
"$BIN/hyq-log" stats --json "$out/short.lcmlog" > "$out/short.json" || fail "stats of a cut log failed"
# two corrupt events in the middle (a sync word zeroed, a channel length of 2^31 - 1)
/usr/bin/python3 - "$out/t.lcmlog" "$out/bad.lcmlog" <<'PY'
import struct, sys
b = bytearray(open(sys.argv[1], "rb").read())
pos, starts = 0, []
while pos < len(b) and len(starts) < 21:
    starts.append(pos)
    cl, dl = struct.unpack_from(">II", b, pos + 20)
    pos += 28 + cl + dl
b[starts[10]:starts[10] + 4] = bytes(4)
struct.pack_into(">I", b, starts[20] + 20, 0x7FFFFFFF)
open(sys.argv[2], "wb").write(b)
PY
"$BIN/hyq-log" stats --json "$out/bad.lcmlog" > "$out/bad.json" || fail "stats of a corrupt log failed"
echo "not a log" > "$out/junk"
"$BIN/hyq-log" stats "$out/junk" > /dev/null 2> "$out/junk.err"; junk_rc=$?

/usr/bin/python3 - "$out" "$junk_rc" <<'PY'
import json, os, sys
d, junk_rc = sys.argv[1], int(sys.argv[2])
orig_all = json.load(open(os.path.join(d, "orig.json")))
orig = {r["channel"]: r for r in orig_all["channels"]}
cut = {r["channel"]: r for r in json.load(open(os.path.join(d, "cut.json")))["channels"]}
counts = dict(l.split() for l in open(os.path.join(d, "count.orig")))
fail = []
def expect(what, got, want):
    print(f"  {what}: {got} (want {want})")
    if got != want:
        fail.append(what)
for ch in ("HYQ_STATE", "HYQ_CMD"):
    expect(f"{ch} lost, untouched log", orig[ch]["lost"], 0)
    expect(f"{ch} messages, untouched log", orig[ch]["messages"], int(counts[ch]))
expect("HYQ_SIM_TRUTH lost estimate, untouched log", orig["HYQ_SIM_TRUTH"]["lost_estimate"], 0)
expect("HYQ_STATE lost", cut["HYQ_STATE"]["lost"], 56)
expect("HYQ_STATE messages", cut["HYQ_STATE"]["messages"], int(counts["HYQ_STATE"]) - 56)
expect("HYQ_STATE longest loss (messages)", cut["HYQ_STATE"]["longest_loss_msgs"], 50)
expect("HYQ_STATE longest gap (ms)", round(cut["HYQ_STATE"]["longest_gap_ms"], 3), 51.0)
expect("HYQ_STATE loss %", round(cut["HYQ_STATE"]["loss_pct"], 6), round(100 * 56 / int(counts["HYQ_STATE"]), 6))
expect("HYQ_STATE longest loss after (s)", cut["HYQ_STATE"]["longest_loss_at_s"], cut["HYQ_STATE"]["longest_gap_at_s"])
expect("HYQ_CMD lost", cut["HYQ_CMD"]["lost"], 1)
expect("HYQ_SIM_TRUTH lost estimate", cut["HYQ_SIM_TRUTH"]["lost_estimate"], 10)
expect("HYQ_SIM_TRUTH gaps", cut["HYQ_SIM_TRUTH"]["gaps"], 1)
expect("HYQ_EVENT loss", cut["HYQ_EVENT"]["loss_from"], None)
table = open(os.path.join(d, "table")).read()
if "longest loss 50 msgs" not in table:
    fail.append("the table does not say 'longest loss 50 msgs'")
# the controller's tick latency, from its last status message (issue 27; hyq-trial's clock is
# the simulated one, so 0 here: tests/hal/check_stream_lost.sh sees real ones)
k = orig["HYQ_STATUS"].get("controller")
print(f"  HYQ_STATUS controller: {k}")
if not k or not 0 <= k["latency_p99_us"] <= k["latency_max_us"] or "latency from a state" not in table:
    fail.append(f"the status's tick latency not reported: {k}")
short = json.load(open(os.path.join(d, "short.json")))
if short["cut_short_at_byte"] is None or not short["warnings"] or short["bad_events"] != 0:
    fail.append(f"a log cut short: cut_short_at_byte {short['cut_short_at_byte']}, "
                f"bad_events {short['bad_events']}, warnings {short['warnings']}")
expect("the untouched log: whole, no bad event", (orig_all["cut_short_at_byte"], orig_all["bad_events"]), (None, 0))
n_short = sum(r["messages"] for r in short["channels"])
expect("messages read from the cut log", n_short, sum(int(v) for k, v in counts.items() if k != "total") - 1)
bad = json.load(open(os.path.join(d, "bad.json")))
expect("the 2 corrupt events counted, each with a warning", (bad["bad_events"], len(bad["warnings"])), (2, 2))
expect("messages read around them", sum(r["messages"] for r in bad["channels"]),
       sum(int(v) for k, v in counts.items() if k != "total") - 2)
err = open(os.path.join(d, "junk.err")).read()
if junk_rc != 1 or os.path.join(d, "junk") not in err:  # refused, the file named
    fail.append(f"a non-log file: exit {junk_rc}, {err.strip()}")
for f in fail:
    print("FAIL:", f)
sys.exit(1 if fail else 0)
PY
[ $? -eq 0 ] || exit 1
# the seq bookkeeping on its own: late (reordered), duplicate, restarted publisher
PYTHONDONTWRITEBYTECODE=1 PYTHONPATH=build/python:tools/log /usr/bin/python3 - <<'PY'
import sys
from hyqlog.stats import SeqTracker
cases = [([1, 2, 4, 3, 5], dict(lost=0, late=1, dups=0, restarts=0)),
         ([1, 2, 2, 3, 7], dict(lost=3, late=0, dups=1, restarts=0, max_burst=3)),
         ([5000, 5001, 1, 2, 4], dict(lost=1, late=0, dups=0, restarts=1))]
fail = 0
for seqs, want in cases:
    t = SeqTracker()
    for i, s in enumerate(seqs):
        t.add(s, 1000 * i)
    got = {k: getattr(t, k) for k in want}
    print(f"  seq {seqs}: {got}")
    if got != want:
        print(f"FAIL: want {want}")
        fail = 1
sys.exit(fail)
PY
