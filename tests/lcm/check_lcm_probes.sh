#!/usr/bin/env bash
# Issue 13, probes 1-2 and their kin, at the library: the hostile datagrams of hyq-lcm-fuzz
# --probe, over real UDP multicast on loopback, to a subscriber of HYQ_GAIT_CMD that locks its
# memory like hyqctl (mlockall). Two builds of the same subscriber:
#   hyq-lcm-rx         the project's liblcm: one process takes every probe; after each it must
#                      be alive, have delivered nothing forged, have received the well-formed
#                      message sent after the probe, and have VmLck/VmHWM within +20 MB.
#   hyq-lcm-rx-debian  Debian's liblcm 1.3.1, a fresh process per probe: what each probe does
#                      to it is reported (a crash, a forged delivery, an allocation), never
#                      failed on: it shows the probes reach the bugs the patches fix.
# About 15 s.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/../hal/lcm_loop.sh"
need hyq-lcm-rx hyq-lcm-fuzz
debian=1
[[ -x $HELPERS/hyq-lcm-rx-debian ]] ||
  { debian=0; echo "note: $HELPERS/hyq-lcm-rx-debian not built (no liblcm-dev): no unpatched run"; }
url=$(pick_url)
$RUN "$HELPERS/hyq-lcm-rx" --lcm "$url" --channel HYQ_GAIT_CMD --duration 0.01 >"$tmp/udpm.log" 2>&1 ||
  skip "LCM cannot open $url here (no multicast route?): $(head -n 1 "$tmp/udpm.log")"
limit_kb=$((20 * 1024))
valid_size=63 # the encoded hyq_gait_cmd_t hyq-lcm-fuzz --valid sends (8 B fingerprint + 55 B)
mapfile -t probes < <("$BIN/hyq-lcm-fuzz" --list)

kb() { awk -v k="$1:" '$1 == k {print $2}' "/proc/$2/status" 2>/dev/null; }

# start_rx BINARY LOG: a subscriber on $url, pid in $rx once it listens.
start_rx() {
  $RUN "$HELPERS/$1" --lcm "$url" --channel HYQ_GAIT_CMD --mlock >"$2" 2>&1 &
  rx=$!; pids+=("$rx")
  wait_grep "$2" "^listening" 10 || fail "$1 did not start"
  grep -q "mlock ok" "$2" || echo "note: $1 could not lock its memory ($(head -n 1 "$2")):" \
    "VmLck stays 0, VmHWM still counts what liblcm touches"
}

# send PROBE LOG: the probe, then a well-formed message; waits (2 s at most) for the latter.
# Sets got (the recv lines of this probe, space-separated sizes).
send() {
  local before valid0 i
  before=$(grep -c '^recv ' "$2"); valid0=$(grep -c "^recv .* size=$valid_size\$" "$2")
  "$BIN/hyq-lcm-fuzz" --lcm "$url" --probe "$1" --valid >"$tmp/fuzz.log" 2>&1 ||
    fail "hyq-lcm-fuzz --probe $1: $(cat "$tmp/fuzz.log")"
  for (( i = 0; i < 40; i++ )); do
    (( $(grep -c "^recv .* size=$valid_size\$" "$2") > valid0 )) && break
    kill -0 "$rx" 2>/dev/null || break
    sleep 0.05
  done
  sleep 0.05 # anything forged the probe made it deliver comes before the valid one
  got=$(grep '^recv ' "$2" | tail -n +"$((before + 1))" | sed 's/.*size=//' | tr '\n' ' ')
}

# What a probe may legitimately deliver besides the well-formed message: the controls.
expected() {
  case $1 in
    lc03-valid) echo "70000 $valid_size";;
    *) echo "$valid_size";;
  esac
}

printf '%-16s %-44s %s\n' probe "project liblcm (patched)" "Debian liblcm 1.3.1 (unpatched)"
# -- patched: one subscriber for every probe
plog=$tmp/rx-patched.log
start_rx hyq-lcm-rx "$plog"
p_rx=$rx
lck0=$(kb VmLck "$p_rx"); hwm0=$(kb VmHWM "$p_rx")
declare -A p_out
bad=0
for p in "${probes[@]}"; do
  tries=1; [[ $p == lc03-valid ]] && tries=3 # a control: a full-size datagram can be dropped
  for (( t = 1; t <= tries; t++ )); do
    send "$p" "$plog"
    [[ $got == "$(expected "$p") " ]] && break
  done
  if ! kill -0 "$p_rx" 2>/dev/null; then
    wait "$p_rx"; p_out[$p]="FAIL: died (exit $?)"; bad=1; break
  fi
  dl=$(( $(kb VmLck "$p_rx") - lck0 )); dh=$(( $(kb VmHWM "$p_rx") - hwm0 ))
  if [[ $got != "$(expected "$p") " ]]; then
    p_out[$p]="FAIL: delivered sizes [${got% }]"; bad=1
  elif (( dl > limit_kb || dh > limit_kb )); then
    p_out[$p]="FAIL: +$((dl / 1024)) MB locked, +$((dh / 1024)) MB peak"; bad=1
  else
    p_out[$p]=$(printf 'ok (+%d kB locked, +%d kB peak)' "$dl" "$dh")
  fi
done

# -- unpatched: a fresh subscriber per probe
declare -A d_out
crashed=()
for p in "${probes[@]}"; do
  (( debian )) || break
  dlog=$tmp/rx-debian-$p.log
  start_rx hyq-lcm-rx-debian "$dlog"
  lck0d=$(kb VmLck "$rx"); hwm0d=$(kb VmHWM "$rx")
  send "$p" "$dlog"
  sleep 0.1
  if ! kill -0 "$rx" 2>/dev/null; then
    rc=0; wait "$rx" || rc=$?
    sig=""; (( rc > 128 )) && sig=" SIG$(kill -l $((rc - 128)) 2>/dev/null)"
    d_out[$p]="CRASHED (exit $rc$sig)"; crashed+=("$p")
    continue
  fi
  dl=$(( $(kb VmLck "$rx") - lck0d )); dh=$(( $(kb VmHWM "$rx") - hwm0d ))
  note=""
  [[ $got != "$(expected "$p") " && $p != lc03-over-cap ]] && note="delivered [${got% }]; "
  [[ $p == lc03-over-cap ]] && note="delivered [${got% }] (over the patched cap); "
  if (( dl > limit_kb || dh > limit_kb )); then
    note+="+$((dl / 1024)) MB locked, +$((dh / 1024)) MB peak"
  else
    note+="ok"
  fi
  d_out[$p]=$note
  stop TERM "$rx"
done

for p in "${probes[@]}"; do
  printf '%-16s %-44s %s\n' "$p" "${p_out[$p]:-not run}" "${d_out[$p]:-}"
done
echo "unpatched Debian liblcm: crashed on ${#crashed[@]} probe(s): ${crashed[*]:-none}" \
     "(expected at least frag-wrap: issue 13 probe 1)"
(( bad == 0 )) || fail "the project's liblcm did not hold (table above)"
kill -0 "$p_rx" 2>/dev/null || fail "hyq-lcm-rx died"
stop TERM "$p_rx"
[[ $rc == 0 ]] || fail "hyq-lcm-rx exit status $rc"
echo "ok: ${#probes[@]} probes: the project's liblcm stayed up, delivered nothing forged," \
     "received the message after each, memory within +$((limit_kb / 1024)) MB"
