#!/usr/bin/env bash
# Issue 13, "Done when": hyqctl survives hostile LCM datagrams over real UDP multicast. A
# trotting hyqctl --hal sim://URL (real-time mode with locked memory when it may, as on the
# robot; FUZZ_NO_RT=1 adds --no-rt) and hyq-sim --realtime on a private port; hyq-lcm-fuzz sends
# FUZZ_COUNT datagrams (default 10^5; `make fuzz-lcm`: 10^6) at FUZZ_RATE per second (default
# 20000), seed FUZZ_SEED, random and structured, on every project channel. Passes if hyqctl is
# alive afterwards, still publishes its status, exits 0 on SIGTERM, and its VmLck and VmRSS
# (sampled every 0.1 s) never rose more than 20 MB above their level before the fuzz. Prints what
# was sent and what hyqctl counted (malformed gait commands and states, lost-stream episodes).
# Whether the robot kept trotting is not judged: forged states and commands that decode are
# issue 13's other probes. About 10 s for 10^5 datagrams.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/../hal/lcm_loop.sh"
need hyqctl hyq-sim hyq-lcm-fuzz hyq-lcm-probe
count=${FUZZ_COUNT:-100000}
rate=${FUZZ_RATE:-20000}
seed=${FUZZ_SEED:-1}
limit_kb=$((20 * 1024))
url=$(pick_url)
need_udpm "$url"
rt=(); [[ ${FUZZ_NO_RT:-0} == 1 ]] && rt=(--no-rt)

$RUN "$BIN/hyq-sim" --realtime --lcm "$url" --quiet >"$tmp/hyq-sim.log" 2>"$tmp/hyq-sim.err" &
sim=$!; pids+=("$sim")
$RUN "$BIN/hyqctl" --hal "sim://$url" --autostart --config "$conf" "${rt[@]}" \
  >"$tmp/hyqctl.log" 2>&1 &
ctl=$!; pids+=("$ctl")
wait_grep "$tmp/hyqctl.log" "loop" 10 || fail "hyqctl did not start"
sleep 1 # trotting, memory settled

kb() { awk -v k="$1:" '$1 == k {print $2}' "/proc/$2/status" 2>/dev/null; }
sample() {
  while kill -0 "$ctl" 2>/dev/null; do
    echo "$(kb VmRSS "$ctl") $(kb VmLck "$ctl") $(kb VmHWM "$ctl") $(kb VmRSS "$sim")"
    sleep 0.1
  done
}
rss0=$(kb VmRSS "$ctl"); lck0=$(kb VmLck "$ctl"); hwm0=$(kb VmHWM "$ctl"); srss0=$(kb VmRSS "$sim")
sample >"$tmp/mem.log" &
sampler=$!; pids+=("$sampler")

t0=$(date +%s.%N)
"$BIN/hyq-lcm-fuzz" --lcm "$url" --count "$count" --rate "$rate" --seed "$seed" \
  >"$tmp/fuzz.log" 2>&1 || fail "hyq-lcm-fuzz failed: $(tail -n 3 "$tmp/fuzz.log")"
sleep 0.5
kill -0 "$ctl" 2>/dev/null || { stop TERM "$ctl"; fail "hyqctl died during the fuzz (exit $rc)"; }
# Still working: its status on LCM.
$RUN "$HELPERS/hyq-lcm-probe" --lcm "$url" --duration 0.5 >"$tmp/after.log" 2>&1
n_status=$(kv "$tmp/after.log" n status)
sim_alive=yes; kill -0 "$sim" 2>/dev/null || sim_alive="no ($(tail -n 1 "$tmp/hyq-sim.err"))"
kill "$sampler" 2>/dev/null; wait "$sampler" 2>/dev/null
stop TERM "$ctl"
ctl_rc=$rc
stop TERM "$sim"
dt=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", b - a}')

read -r rss_max lck_max srss_max < <(awk 'BEGIN {r = l = s = 0}
  $1 > r {r = $1} $2 > l {l = $2} $4 > s {s = $4} END {print r, l, s}' "$tmp/mem.log")
hwm1=$(awk 'END {print $3}' "$tmp/mem.log")
l=$tmp/hyqctl.log
mode=$(grep -o "^hyqctl: [a-z -]*loop[a-z ]*([^)]*)" "$l" | head -n 1)
echo "$(cat "$tmp/fuzz.log")"
echo "${mode:-hyqctl: mode not found}"
echo "hyqctl memory, kB: VmRSS $rss0 -> max $rss_max (+$((rss_max - rss0))), VmLck $lck0 -> max" \
     "$lck_max (+$((lck_max - lck0))), VmHWM $hwm0 -> $hwm1 (+$((hwm1 - hwm0))); hyq-sim VmRSS" \
     "$srss0 -> max $srss_max; $(wc -l <"$tmp/mem.log") samples"
grep "^hyqctl: [0-9]* ticks" "$l" | sed 's/^/counted: /'
grep "^hyqctl: hal sim:" "$l" | sed 's/^/counted: /'
echo "hyq-sim alive after the fuzz: $sim_alive; status messages in 0.5 s after it: ${n_status:-0}"
[[ $ctl_rc == 0 ]] || fail "hyqctl exit status $ctl_rc after SIGTERM"
(( ${n_status:-0} > 0 )) || fail "hyqctl published no status after the fuzz"
(( rss_max - rss0 <= limit_kb )) || fail "hyqctl VmRSS rose $(( (rss_max - rss0) / 1024 )) MB"
(( lck_max - lck0 <= limit_kb )) || fail "hyqctl VmLck rose $(( (lck_max - lck0) / 1024 )) MB"
[[ $(ctl_val hal) == sim && -n $(ctl_val hal.malformed) && -n $(ctl_val gait_malformed) ]] ||
  fail "hyqctl printed no counters (its result line)"
echo "ok: hyqctl survived $count datagrams in ${dt} s, memory within +$((limit_kb / 1024)) MB"
