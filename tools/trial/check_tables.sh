#!/usr/bin/env bash
# make heights / make trials plumbing (tools/trial/tables.py): SEEDS is parsed (a count, a
# range, a list; bad ones refused with exit 2 before any trial runs); a two-trial heights run
# (4 cm, seed 3, adapt off and on) prints a progress line per trial on stderr, writes both
# results and the PNG, and its table counts exactly those results. About 4 s.
. "$(dirname "$0")/../../tests/lib/check.sh"
t=tools/trial/tables.py
[[ $(/usr/bin/python3 $t seeds 3 | tr '\n' ' ') == "1 2 3 " &&
   $(/usr/bin/python3 $t seeds 4-6 | tr '\n' ' ') == "4 5 6 " &&
   $(/usr/bin/python3 $t seeds 1-2,9 | tr '\n' ' ') == "1 2 9 " ]] &&
  ok "SEEDS: a count, a range, a list" || bad "SEEDS parsing"
for s in x 5-2 1,1 0; do
  rc=0; O=$tmp BIN=$BIN bash tools/trial/heights.sh "$s" 4 >/dev/null 2>"$tmp/err" || rc=$?
  [[ $rc == 2 ]] && grep -q "SEEDS=" "$tmp/err" && [[ ! -s $tmp/heights/results.jsonl ]] ||
    bad "heights.sh SEEDS='$s': exit $rc, $(head -c 200 "$tmp/err")"
done
ok "bad SEEDS refused before any trial"
O=$tmp BIN=$BIN SEEDS=3-3 HEIGHTS=4 bash tools/trial/heights.sh >"$tmp/out" 2>"$tmp/err" || bad "heights.sh exit $?"
cat "$tmp/err"
(( $(grep -c '^\[[12]/2\] 4 cm adapt o[nf]f* *seed   3 ' "$tmp/err") == 2 )) &&
  ok "a progress line per trial" || bad "progress lines"
(( $(wc -l <"$tmp/heights/results.jsonl") == 2 )) || bad "results.jsonl: $(wc -l <"$tmp/heights/results.jsonl") lines"
ok_runs=$(/usr/bin/python3 -c 'import json,sys; print(sum(json.loads(l)["result"]["success"] for l in open(sys.argv[1])))' "$tmp/heights/results.jsonl")
cat "$tmp/out"
got=$(json_get "@$tmp/heights/heights.json" '"%d/%d" % (sum(c["success"] for c in d["cells"]), sum(c["runs"] for c in d["cells"]))')
[[ $got == "$ok_runs/2" ]] && ok "the table counts the results: $got" || bad "table $got, results $ok_runs/2"
[[ $(head -c 8 "$tmp/heights/heights.png" | od -An -tx1 | tr -d ' ') == 89504e470d0a1a0a ]] &&
  ok "heights.png written" || bad "no heights.png"
check_done
