#!/usr/bin/env bash
# hyq-log export of a hyq-trial log: the MCAP holds exactly as many messages per channel as the
# LCM log, the CSVs as many rows. The LCM log is counted by lcmlog-tool (liblcm's own eventlog
# reader), the MCAP by the mcap library (iterating the messages, not trusting the summary),
# the CSVs by Python's csv module; each MCAP message must be JSON with its schema's fields.
. "$(dirname "$0")/../../tests/lib/check.sh"
py=build/venv/bin/python
helper=$HELPERS/lcmlog-tool
need_py "tools/deps.sh installs it in build/venv" "$py" mcap
out=$tmp
"$BIN/hyq-trial" --seed 5 --duration 5 --quiet --log "$out/t.lcmlog" > "$out/trial.json" ||
  fail "hyq-trial failed"
"$helper" count "$out/t.lcmlog" > "$out/lcm.count" || fail "lcmlog-tool failed"
"$BIN/hyq-log" export "$out/t.lcmlog" --format mcap --out "$out/t.mcap" || fail "export mcap failed"
"$BIN/hyq-log" export "$out/t.lcmlog" --format csv --out "$out/csv" || fail "export csv failed"

"$py" - "$out" <<'PY'
import csv, json, os, re, sys
from mcap.reader import make_reader

d = sys.argv[1]
want = {}
for line in open(os.path.join(d, "lcm.count")):
    ch, n = line.split()
    if ch != "total":
        want[ch] = int(n)
fail = []
if len(want) < 5 or min(want.values()) < 10:
    fail.append(f"the trial log looks too small to test: {want}")

got, schemas = {}, {}
with open(os.path.join(d, "t.mcap"), "rb") as fh:
    r = make_reader(fh)
    for schema, channel, msg in r.iter_messages():
        got[channel.topic] = got.get(channel.topic, 0) + 1
        if schema is None or schema.encoding != "jsonschema" or channel.message_encoding != "json":
            fail.append(f"{channel.topic}: schema/message encoding not jsonschema/json")
            break
        if schema.id not in schemas:
            schemas[schema.id] = json.loads(schema.data)
        js = schemas[schema.id]
        m = json.loads(msg.data)
        if sorted(m) != sorted(js["properties"]):
            fail.append(f"{channel.topic}: fields {sorted(m)} differ from the schema's")
            break
        for k, p in js["properties"].items():
            if p["type"] == "array" and len(m[k]) != p["minItems"]:
                fail.append(f"{channel.topic}.{k}: {len(m[k])} elements, schema says {p['minItems']}")
        if fail:
            break
for ch in sorted(set(want) | set(got)):
    print(f"  {ch:14s} lcm log {want.get(ch, 0):6d}  mcap {got.get(ch, 0):6d}")
    if want.get(ch) != got.get(ch):
        fail.append(f"{ch}: {want.get(ch)} messages in the LCM log, {got.get(ch)} in the MCAP")

for ch, n in want.items():
    fn = os.path.join(d, "csv", ch + ".csv")
    if not os.path.exists(fn):
        fail.append(f"no {fn}")
        continue
    rows = list(csv.reader(open(fn, newline="")))
    head, body = rows[0], rows[1:]
    if len(body) != n:
        fail.append(f"{ch}.csv: {len(body)} rows, the LCM log has {n} messages")
    if any(len(r) != len(head) for r in body):
        fail.append(f"{ch}.csv: rows with a column count other than the header's ({len(head)})")
st = list(csv.DictReader(open(os.path.join(d, "csv", "HYQ_STATE.csv"), newline="")))
if "q_rad_RH_KFE" not in st[0] or [int(r["seq"]) for r in st] != list(range(int(st[0]["seq"]), int(st[0]["seq"]) + len(st))):
    fail.append("HYQ_STATE.csv: no q_rad_RH_KFE column, or seq not consecutive")
ev = list(csv.DictReader(open(os.path.join(d, "csv", "HYQ_EVENT.csv"), newline="")))
rfx_kind = int(re.search(r"KIND_REFLEX_START\s*=\s*(\d+)", open("lcm_types/event_t.lcm").read()).group(1))
n_rfx = sum(1 for r in ev if int(r["kind"]) == rfx_kind)
want_rfx = json.load(open(os.path.join(d, "trial.json")))["reflex_triggers"]
if want_rfx == 0 or n_rfx != want_rfx:
    fail.append(f"HYQ_EVENT.csv: {n_rfx} REFLEX_START events, the trial counted {want_rfx}")
for f in fail:
    print("FAIL:", f)
sys.exit(1 if fail else 0)
PY
[[ $? == 0 ]] || fail "export check failed"
# Extreme times (issue 27): the log's first 20 events with the log timestamp and each message's
# utime at INT64_MAX, INT64_MIN and 0 in turn: MCAP export clamps them (said), no traceback.
"$py" - "$out/t.lcmlog" "$out/x.lcmlog" <<'PY' || fail "writing the extreme-time log failed"
import struct, sys
src, dst = sys.argv[1], sys.argv[2]
data = open(src, "rb").read()
out, off, n = bytearray(), 0, 0
times = [2**63 - 1, -2**63, 0]
while off < len(data) and n < 20:
    sync, num, ts, clen, dlen = struct.unpack_from(">IqqII", data, off)
    assert sync == 0xEDA1DA01
    body = bytearray(data[off + 28 + clen:off + 28 + clen + dlen])
    t = times[n % 3]
    body[8:16] = struct.pack(">q", t)  # utime: the first field after the fingerprint
    out += struct.pack(">IqqII", sync, num, t, clen, dlen) + data[off + 28:off + 28 + clen] + body
    off += 28 + clen + dlen
    n += 1
open(dst, "wb").write(out)
PY
"$BIN/hyq-log" export "$out/x.lcmlog" --format mcap --out "$out/x.mcap" >"$out/x.out" 2>"$out/x.err" ||
  fail "export mcap of extreme times failed: $(tail -n 3 "$out/x.err")"
grep -q "Traceback" "$out/x.err" && fail "export mcap of extreme times: a traceback"
grep -q "outside MCAP's range" "$out/x.err" || fail "export mcap of extreme times: not said ($(cat "$out/x.err"))"
"$py" -c "
import sys
from mcap.reader import make_reader
n = sum(1 for _ in make_reader(open(sys.argv[1], 'rb')).iter_messages())
sys.exit(0 if n == 20 else 1)" "$out/x.mcap" || fail "the extreme-time MCAP does not hold the 20 messages"
echo "ok: MCAP export of 20 messages at INT64_MAX, INT64_MIN and 0: clamped and said ($(head -c 120 "$out/x.err"))"
