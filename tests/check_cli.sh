#!/usr/bin/env bash
# Every program in $BIN (the user's programs: test helpers live in $O/tests/helpers): -h and
# --help print a usage that names --help and --version, exit 0; --version prints "NAME VERSION"
# with this build's version ($O/version.txt, git describe at build time), exit 0; a bad option
# exits 2 with a message. The bus tools take one comma-separated interface list and refuse
# space-separated ones with a message saying so; hyq-canmon's old -l and -e name the new
# spellings. No test helper in $BIN. About 2 s.
. "$(dirname "$0")/lib/check.sh"
want_version=$(cat "$O/version.txt" 2>/dev/null) || fail "$O/version.txt missing (run make)"

progs=()
for p in "$BIN"/*; do [[ -f $p && -x $p ]] && progs+=("$p"); done
(( ${#progs[@]} >= 10 )) || bad "only ${#progs[@]} programs in $BIN"
for p in "${progs[@]}"; do
  name=$(basename "$p")
  for h in -h --help; do
    rc=0; "$p" "$h" >"$tmp/out" 2>"$tmp/err" </dev/null || rc=$?
    [[ $rc == 0 ]] || { bad "$name $h: exit $rc ($(head -c 200 "$tmp/err"))"; continue; }
    [[ -s $tmp/out ]] || bad "$name $h: nothing on stdout"
    grep -q -- "--version" "$tmp/out" && grep -q -- "--help" "$tmp/out" ||
      bad "$name $h: the usage does not name --help and --version"
  done
  rc=0; out=$("$p" --version 2>"$tmp/err" </dev/null) || rc=$?
  [[ $rc == 0 ]] || bad "$name --version: exit $rc"
  [[ $out == "$name $want_version" ]] || bad "$name --version: '$out', want '$name $want_version'"
  rc=0; "$p" --no-such-option >/dev/null 2>"$tmp/err" </dev/null || rc=$?
  [[ $rc == 2 && -s $tmp/err ]] || bad "$name --no-such-option: exit $rc, stderr '$(head -c 200 "$tmp/err")' (want 2 and a message)"
  ok "$name: -h, --help, --version ($out), a bad option refused"
done

# The interface list: one comma-separated argument, as in the HAL URL. A refusal exits 2 and its
# message names what to use instead (the comma form, the new option) or the bad list.
refused() { # WHAT WANT PROGRAM ARGS...: exit 2, and stderr names WANT (a fixed string)
  local what=$1 want=$2; shift 2
  local rc=0; "$@" >/dev/null 2>"$tmp/err" </dev/null || rc=$?
  if [[ $rc == 2 ]] && grep -qF -- "$want" "$tmp/err"; then ok "$what"
  else bad "$what: exit $rc, stderr: $(head -c 300 "$tmp/err")"; fi
}
for prog in hyq-canmon hyq-canrec valve-emu can-up; do
  refused "$prog: space-separated interfaces refused, the comma form shown" \
    "vcan0,vcan1" "$BIN/$prog" vcan0 vcan1
  refused "$prog: an empty interface name refused, the list named" "'vcan0,,vcan1'" "$BIN/$prog" vcan0,,vcan1
done
refused "hyq-canmon -l: points to -I (as canplayer)" "-I FILE" "$BIN/hyq-canmon" -l "$tmp/x.log"
refused "hyq-canmon -e: points to -p" "-p N" "$BIN/hyq-canmon" -e 0 -I "$tmp/x.log"
# -I reads a candump -l log: one SYNC frame (id 0x080, counter 7) is decoded.
echo "(1.000000) vcan0 080#07" >"$tmp/one.log"
"$BIN/hyq-canmon" --dump -p 0 -I "$tmp/one.log" | grep -q "SYNC counter=7" &&
  ok "hyq-canmon -I reads a candump log" || bad "hyq-canmon -I did not decode the SYNC"

# hyqctl's run length: --cycles N (ticks on a new state) is documented, a bad count refused; with
# no state at all a --duration still ends the run.
"$BIN/hyqctl" --help | grep -q -- "--cycles N " && echo "ok: hyqctl --help documents --cycles" ||
  bad "hyqctl --help does not document --cycles"
for v in 0 -3 1.5 x ""; do
  refused "hyqctl --cycles '$v' refused" "--cycles '$v': expected a count" "$BIN/hyqctl" --hal sim://memq:// --cycles "$v"
done
rc=0; "$BIN/hyqctl" --hal sim://memq:// --no-rt --cycles 5 --duration 0.1 >/dev/null 2>"$tmp/err" || rc=$?
[[ $rc == 0 ]] && grep -q "duration 0.1 s reached: safe state" "$tmp/err" &&
  echo "ok: hyqctl --cycles without states: --duration ends the run" ||
  bad "hyqctl --cycles 5 --duration 0.1 without states: exit $rc: $(head -c 300 "$tmp/err")"

# LCM's own tools' spelling of the URL option, -l/--lcm-url, beside --lcm (issue 26): the URL
# reaches the one URL check (a tcpq:// URL refused by name).
for spell in -l --lcm-url; do
  refused "hyqctl $spell" "tcpq://x" "$BIN/hyqctl" --hal sim:// "$spell" tcpq://x
  refused "hyq-gait $spell" "tcpq://x" "$BIN/hyq-gait" stop "$spell" tcpq://x
  refused "hyq-sim $spell" "tcpq://x" "$BIN/hyq-sim" --duration 0.1 "$spell" tcpq://x
done
rc=0; "$BIN/hyq-log" events --lcm-url memq:// --timeout 0.2 >/dev/null 2>"$tmp/err" || rc=$?
grep -q "unrecognized arguments" "$tmp/err" && bad "hyq-log events --lcm-url: $(head -c 200 "$tmp/err")" ||
  ok "hyq-log events --lcm-url taken"
# a subcommand's help is its own, not the top-level usage first
"$BIN/hyq-log" events -h 2>&1 | head -n 1 | grep -q "^usage: hyq-log events " &&
  ok "hyq-log events -h: its own usage" || bad "hyq-log events -h: $("$BIN/hyq-log" events -h 2>&1 | head -n 2)"
# hyq-gait without --wait says what it did, not silence
"$BIN/hyq-gait" start --speed 5 --lcm memq:// >/dev/null 2>"$tmp/err" &&
  grep -q "sent on HYQ_GAIT_CMD (request [0-9]*); .*--wait" "$tmp/err" &&
  ok "hyq-gait without --wait: says it sent, and how to see the answer" ||
  bad "hyq-gait start without --wait: $(head -c 200 "$tmp/err")"

# Test helpers are not beside the user's programs.
for h in "$HELPERS"/*; do
  [[ -e $BIN/$(basename "$h") ]] && bad "test helper $(basename "$h") is in $BIN"
done
[[ -d $HELPERS ]] && ok "no test helper of $HELPERS in $BIN"
check_done "cli: ${#progs[@]} programs checked"
