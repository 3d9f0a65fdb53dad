#!/usr/bin/env bash
# Bad specs are refused before anything runs: exit 2, a message naming the bad key, no output
# folder. The values hyq-trial itself refuses are caught too (it is asked, with --print-config).
# A good spec's --dry-run counts its trials. About 3 s.
. "$(dirname "$0")/../../tests/lib/check.sh"
. "$(dirname "$0")/campaign_lib.sh"
n=0
# refused KEY-REGEX SPEC-JSON
refused() {
  local want=$1 spec=$TMP/bad.json st
  n=$((n + 1))
  printf '%s\n' "$2" > "$spec"
  "$CAMPAIGN" "$spec" --out "$TMP/out$n" > "$TMP/stdout" 2> "$TMP/err"; st=$?
  [[ $st == 2 ]] || { cat "$TMP/err"; fail "spec $n ($2): exit $st, not 2"; }
  grep -Eq "$want" "$TMP/err" || { cat "$TMP/err"; fail "spec $n: the message does not name '$want'"; }
  [[ ! -e $TMP/out$n ]] || fail "spec $n: the output folder was created"
  [[ -z $(own_trials) ]] || fail "spec $n: trials running"
  echo "  refused: $(head -n 1 "$TMP/err")"
}
refused 'trial\.sped: .*no option --sped.*speed' '{"trial": {"sped": 0.1}, "seeds": [1]}'
refused 'gird: unknown key' '{"gird": {"speed": [0.1]}, "seeds": [1]}'
refused 'grid\.speed: empty list' '{"grid": {"speed": []}, "seeds": [1]}'
refused 'random\.ranges\.speed: empty range' '{"random": {"n": 3, "seed": 1, "ranges": {"speed": []}}, "seeds": [1]}'
refused 'random\.ranges\.speed: empty range, lo 0\.3 > hi 0\.1' '{"random": {"n": 3, "seed": 1, "ranges": {"speed": [0.3, 0.1]}}, "seeds": [1]}'
refused 'grid\.speed\[1\]: .*takes a number' '{"grid": {"speed": [0.1, "fast"]}, "seeds": [1]}'
refused 'trial\.reflex: .*on\|off' '{"trial": {"reflex": "maybe"}, "seeds": [1]}'
refused 'random\.n: ' '{"random": {"n": 0, "seed": 1, "ranges": {"speed": [0, 0.3]}}, "seeds": [1]}'
refused 'seeds\.count: ' '{"seeds": {"from": 1, "count": "ten"}}'
refused 'seeds: missing' '{"grid": {"speed": [0.1]}}'
refused 'seeds: seed is already set by trial\.seed' '{"trial": {"seed": 3}, "seeds": [1]}'
refused 'trial\.quiet: .*cannot be used' '{"trial": {"quiet": true}, "seeds": [1]}'
# Out of the range hyq-trial --list-options gives: refused from the table; a value only the
# controller's settings rule out (limits.speed): hyq-trial itself refuses it (--print-config).
refused 'grid\.obstacle-distance\[1\]: 0\.3 is below the least value of --obstacle-distance' '{"grid": {"obstacle-distance": [0.65, 0.3]}, "seeds": [1]}'
refused 'random\.ranges\.obstacle-height\[1\]: 0\.9 is above the largest value' '{"random": {"n": 2, "seed": 1, "ranges": {"obstacle-height": [0, 0.9]}}, "seeds": [1]}'
refused 'random\.ranges\.friction\[0\]: -0\.1 is below' '{"random": {"n": 2, "seed": 1, "ranges": {"friction": [-0.1, 1]}}, "seeds": [1]}'
refused 'grid\.speed\[1\] = 0\.5: hyq-trial refuses it' '{"grid": {"speed": [0.1, 0.5]}, "seeds": [1]}'
refused 'compare: names a grid option' '{"grid": {"speed": [0.1]}, "compare": "reflex", "seeds": [1]}'
refused 'bad\.json: not valid JSON' '{"grid": {"speed": [0.1,]}}'
refused 'bad\.json: the spec is a JSON object' '[1, 2]'

printf '%s\n' '{"grid": {"speed": [0.1, 0.2], "step-height": [0.05, 0.07, 0.09]}, "trial": {"reflex": "off"},
  "seeds": {"from": 1, "count": 4}}' > "$TMP/good.json"
"$CAMPAIGN" "$TMP/good.json" --out "$TMP/good" --dry-run > "$TMP/dry.txt" 2>&1 || { cat "$TMP/dry.txt"; fail "good spec refused"; }
grep -q '^24 trials$' "$TMP/dry.txt" || { cat "$TMP/dry.txt"; fail "good spec: not 24 trials"; }
grep -q -- '--reflex off --seed 1 --speed 0.1 --step-height 0.05$' "$TMP/dry.txt" || { cat "$TMP/dry.txt"; fail "first trial's command"; }
[[ ! -e $TMP/good ]] || fail "--dry-run created the output folder"
echo "spec: $n bad specs refused with the key named; ok"
