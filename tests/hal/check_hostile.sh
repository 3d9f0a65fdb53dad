#!/usr/bin/env bash
# Hostile input and faults over real LCM (issue 13; docs/reliability.md has the table). Each
# case starts hyq-sim and hyqctl (the default config unless said) on a multicast port of its
# own, attacks, and checks that nothing crashed, the robot did not fall and the controller
# said what happened:
#   lost-cmd   lockstep, the command answering state 1500 lost (hyq-sim --drop-cmd): the
#              simulator resends that state, the HAL answers it again; no lost stream (probe 5)
#   seq-max    lockstep, forged states of the live stream with seq near INT64_MAX: dropped as
#              jumps, the real stream goes on (probe 4)
#   seq-ahead  realtime, one state of the live stream with seq + 500 (and 0.5 s ahead), then
#              one a second for 2 s: held as ahead of the stream, dropped when it goes on; no
#              safe state (issue 27: one such datagram had the controller go safe at once)
#   restart    a second hyq-sim after the first (a new stream): the HAL follows it and says
#              so, the controller goes safe (the state went back in time), stop then start
#              is accepted again (probe 4, no lock-out)
#   flood      realtime, 10^5 refused gait commands as fast as they go: no fall, no state
#              stream lost; then a stalled simulator: the controller goes safe and a listener
#              in the flood hears it (the event, or the status if the flood took the event; 6, 7)
#   stop-flood realtime, hyq-gait stop --wait during a flood of 10^5 refused gait commands: the
#              stop arrives (HYQ_STOP, on the loop's socket of its own), the trot stops, and
#              the answer printed is the stop's own, not a refusal of the flood (issue 27: the
#              stop was lost 2 of 2, and the flood's "refused" printed as its answer); the robot
#              stands through the rest of the flood
#   interleave realtime, 3000 forged states of another stream at 1 kHz: dropped, said, no
#              fall (probe 9)
#   torque     realtime, joint commands of 1e6 N m to hyq-sim: applied at most 150 N m (13)
#   cmd-future realtime, 3 joint commands answering state 2^62 to hyq-sim: dropped as ahead of
#              what it published, the genuine commands after them taken (issue 27: one such
#              command had hyq-sim ignore every later one as late; the robot collapsed)
#   sigstop    realtime, hyqctl stopped for 80 ms: late wake-ups and overruns counted (12);
#              the simulated valves safe within 20 ms of simulated time of the last answer
#   sigkill    realtime, hyq-sim killed: the stream lost after safety.stale_timeout_s (the one
#              timeout; issue 27: --lost-after made it 0.3 s), then the safe state
# HOSTILE_CASES="lost-cmd flood" runs a subset.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/lcm_loop.sh"
need hyqctl hyq-sim hyq-lcm-probe hyq-gait
attack=$HELPERS/hyq-lcm-attack
[[ -x $attack ]] || fail "$attack is not built"
cases=${HOSTILE_CASES:-lost-cmd seq-max seq-ahead restart flood stop-flood interleave torque cmd-future sigstop sigkill}

# start URL MODE DURATION [hyq-sim args]: hyq-sim (json in $tmp/sim.json), a probe, hyqctl
# --autostart. Sets sim, probe, ctl.
start() {
  local url=$1 mode=$2 dur=$3; shift 3
  $RUN "$HELPERS/hyq-lcm-probe" --lcm "$url" --duration 120 >"$tmp/probe.log" 2>&1 &
  probe=$!; pids+=("$probe")
  wait_grep "$tmp/probe.log" "^listening" 10 || fail "hyq-lcm-probe did not start"
  $RUN "$BIN/hyqctl" --hal "sim://$url" --autostart "${CTL_ARGS[@]}" >"$tmp/hyqctl.log" 2>&1 &
  ctl=$!; pids+=("$ctl")
  wait_grep "$tmp/hyqctl.log" "loop" 10 || fail "hyqctl did not start"
  $RUN "$BIN/hyq-sim" "--$mode" --duration "$dur" --obstacle-height 0 --lcm "$url" "$@" \
    >"$tmp/sim.json" 2>"$tmp/sim.err" &
  sim=$!; pids+=("$sim")
}
# finish: waits for hyq-sim, stops hyqctl (SIGTERM) and the probe.
finish() {
  wait "$sim" || fail "hyq-sim exit status $?"
  stop TERM "$ctl"
  [[ $rc == 0 ]] || fail "hyqctl exit status $rc after SIGTERM"
  stop TERM "$probe"
}
not_fallen() {
  [[ $(json_get "@$tmp/sim.json" 'd["fell"]') == false ]] || fail "$1: the robot fell ($(head -c 200 "$tmp/sim.json"))"
}
hal_count() { ctl_val "hal.sim.$1"; } # the sim backend's own counter NAME at hyqctl's exit
sim_link() { json_get "@$tmp/sim.json" "d['link']['$1']"; } # hyq-sim's count of the commands
# with_load CASE SECONDS: stress-ng on every core for SECONDS (sets load), or a skip.
with_load() {
  command -v stress-ng >/dev/null || skip "$1: stress-ng is not installed (tools/deps.sh build)"
  stress-ng --cpu "$(nproc)" --timeout "$2s" >/dev/null 2>&1 &
  load=$!; pids+=("$load")
  sleep 1
}
# kill_sim CASE: a realtime trot, hyq-sim SIGKILLed in it; sets ms, hyqctl's "no state for MS ms"
# when it took the stream for lost (the safe state follows in the same tick).
kill_sim() {
  start "$url" realtime 30
  wait_grep "$tmp/probe.log" "^event kind=9 .*trot started" 10 || fail "$1: no trot"
  sleep 1
  kill -KILL "$sim"; wait "$sim" 2>/dev/null
  wait_grep "$tmp/hyqctl.log" "^hyqctl: event 7: safe state" 5 || fail "$1: no safe state"
  ms=$(sed -n 's/^hyqctl: event 5: state stream lost: no state for \([0-9.]*\) ms.*/\1/p' "$tmp/hyqctl.log" | head -n 1)
}
# The controller's defaults where the simulator can run at realtime priority (the stream counts
# as lost after safety.stale_timeout_s, 50 ms); without it a busy 2-vCPU VM pauses hyq-sim for
# 100 ms now and then, which is a lost stream, rightly: those runs get lcm_loop.sh's 0.5 s.
if chrt -f 1 true 2>/dev/null; then RT_ARGS=(); else RT_ARGS=(--config "$conf"); fi
LOCKSTEP_ARGS=(--config "$conf") # not about a lost stream; a lockstep hyq-sim is a normal process
CTL_ARGS=("${RT_ARGS[@]}")

for c in $cases; do
  CTL_ARGS=("${RT_ARGS[@]}")
  url=$(pick_url)
  need_udpm "$url"
  case $c in
  lost-cmd)
    CTL_ARGS=("${LOCKSTEP_ARGS[@]}")
    start "$url" lockstep 3 --drop-cmd 1500
    finish
    [[ $(sim_link cmds_dropped) == 1 ]] || fail "lost-cmd: hyq-sim did not drop the command ($(sim_link cmds_dropped))"
    [[ $(hal_count resends) -ge 1 ]] || fail "lost-cmd: the resent state was not answered ($(hal_count resends))"
    [[ $(ctl_val lost_episodes) == 0 ]] || fail "lost-cmd: the stream was taken for lost ($(ctl_val lost_episodes))"
    grep -q "^event kind=7 .*safe state:" "$tmp/probe.log" && fail "lost-cmd: the controller went safe"
    not_fallen lost-cmd
    echo "ok: lost-cmd: one lost command, the state resent and answered again ($(hal_count resends)), no lost stream"
    ;;
  seq-max)
    # 30 s (about 5 s of wall time here): lockstep runs faster than real time; with 4 s the
    # real stream once ended before the 0.25 s attack did, and the HAL, 100 ms later, took the
    # forged stream for a restarted one (safe at once, as a restart is)
    CTL_ARGS=("${LOCKSTEP_ARGS[@]}")
    start "$url" lockstep 30
    wait_grep "$tmp/probe.log" "^event kind=9 .*trot started" 10 || fail "seq-max: no trot"
    sleep 0.5
    $attack --lcm "$url" seq-max --count 50 --rate 200 >"$tmp/attack.log" 2>&1 || fail "seq-max: attack failed: $(cat "$tmp/attack.log")"
    finish
    # far ahead in seq and time: jumps (stale if the live stream was already past their time)
    [[ $(( $(hal_count jumps) + $(hal_count stale) )) -ge 50 && $(hal_count jumps) -ge 1 ]] ||
      fail "seq-max: forged states not dropped (jumps $(hal_count jumps), stale $(hal_count stale))"
    grep -q "^event kind=5 .*hal sim: dropped .* [1-9][0-9]* jumps" "$tmp/probe.log" || fail "seq-max: not said as an event"
    grep -q "^event kind=7 .*safe state:" "$tmp/probe.log" && fail "seq-max: the controller went safe"
    not_fallen seq-max
    echo "ok: seq-max: $(hal_count jumps) forged states far ahead dropped, the real stream went on to the end"
    ;;
  seq-ahead)
    start "$url" realtime 5
    wait_grep "$tmp/probe.log" "^event kind=9 .*trot started" 10 || fail "seq-ahead: no trot"
    sleep 0.3
    $attack --lcm "$url" seq-ahead --count 3 --rate 1 >"$tmp/attack.log" 2>&1 || fail "seq-ahead: attack failed: $(cat "$tmp/attack.log")"
    finish
    [[ $(hal_count jumps) -ge 3 ]] || fail "seq-ahead: the states ahead were not dropped (jumps $(hal_count jumps))"
    grep -q "^event kind=7 .*safe state:" "$tmp/probe.log" && fail "seq-ahead: the controller went safe: $(grep '^event kind=7' "$tmp/probe.log" | head -n 1)"
    not_fallen seq-ahead
    echo "ok: seq-ahead: 3 states 500 ahead of the live stream dropped ($(hal_count jumps) jumps), no safe state, no fall"
    ;;
  restart)
    # the restart must not look like a lost stream: the HAL decides
    printf 'safety.stale_timeout_s = 1\n' >"$tmp/restart.conf"
    CTL_ARGS=(--config "$tmp/restart.conf")
    start "$url" lockstep 1
    wait "$sim" || fail "restart: first hyq-sim exit status $?"
    $RUN "$BIN/hyq-sim" --lockstep --duration 2 --obstacle-height 0 --lcm "$url" >"$tmp/sim.json" 2>"$tmp/sim.err" &
    sim=$!; pids+=("$sim")
    wait_grep "$tmp/probe.log" "^event kind=5 .*state stream restarted" 10 || fail "restart: the new stream was not followed"
    wait_grep "$tmp/probe.log" "^event kind=7 .*safe state:" 10 || fail "restart: no safe state after the state went back in time"
    "$BIN/hyq-gait" stop --lcm "$url" >/dev/null && sleep 0.2 &&
      "$BIN/hyq-gait" start --lcm "$url" >/dev/null || fail "restart: hyq-gait failed"
    wait_grep "$tmp/probe.log" "^event kind=9 .*trot started" 10 || fail "restart: start refused after the restart (lock-out)"
    grep -q "^event kind=6 " "$tmp/probe.log" && fail "restart: a command was refused: $(grep '^event kind=6' "$tmp/probe.log" | head -n 1)"
    finish
    [[ $(hal_count switches) == 1 ]] || fail "restart: switches $(hal_count switches)"
    echo "ok: restart: the new stream followed and said, safe, then stop and start accepted"
    ;;
  flood)
    start "$url" realtime 6
    wait_grep "$tmp/probe.log" "^event kind=9 .*trot started" 10 || fail "flood: no trot"
    sleep 1
    $attack --lcm "$url" flood-gait --count 100000 >"$tmp/attack.log" 2>&1 || fail "flood: attack failed"
    sleep 0.5
    # a stalled simulator during a flood: the SAFE_STATE event must still come
    $attack --lcm "$url" flood-gait --count 30000 >>"$tmp/attack.log" 2>&1 &
    flood2=$!
    kill -STOP "$sim"; sleep 0.6; kill -CONT "$sim"
    wait "$flood2"
    finish
    grep -q "^hyqctl: event 7: safe state:" "$tmp/hyqctl.log" || fail "flood: the controller did not go safe"
    # LCM over UDP does not promise delivery: a listener drowned by the flood (as the probe is)
    # may lose the one event datagram, but the status of every period says the state too
    if grep -q "^event kind=7 .*safe state:" "$tmp/probe.log"; then
      heard="the SAFE_STATE event heard"
    elif grep -q "^status .* ctl_state=2 " "$tmp/probe.log"; then
      heard="the SAFE_STATE event lost at the flooded listener, the status said SAFE"
    else
      fail "flood: the listener heard neither the SAFE_STATE event nor a SAFE status"
    fi
    python3 - "$tmp/sim.json" <<'PY' || fail "flood: the robot fell before the stall: $(head -c 300 "$tmp/sim.json")"
import json, sys
d = json.loads(open(sys.argv[1]).read().strip().splitlines()[-1])
# the stall (0.6 s, safe) may let it sag at the end; not the flood
sys.exit(0 if d["sim_time_s"] > 5.9 else 1)
PY
    echo "ok: flood: $(head -n 1 "$tmp/attack.log"); trotted through it; safe during a second flood: $heard"
    ;;
  stop-flood)
    start "$url" realtime 8
    wait_grep "$tmp/probe.log" "^event kind=9 .*trot started" 10 || fail "stop-flood: no trot"
    sleep 0.5
    $attack --lcm "$url" flood-gait --count 100000 >"$tmp/attack.log" 2>&1 &
    flood=$!
    sleep 1
    ans=$("$BIN/hyq-gait" stop --wait --lcm "$url" 2>&1); arc=$?
    wait "$flood"
    finish
    [[ $arc == 0 && $ans == "accepted: gait: action 2"* ]] || fail "stop-flood: hyq-gait stop --wait said '$ans' (exit $arc)"
    [[ $(ctl_val stops) == 1 ]] || fail "stop-flood: hyqctl took $(ctl_val stops) stops on HYQ_STOP"
    # the listener is in the flood too: the event, or a status that says idle (0) after it
    grep -q "^event kind=9 .*stop: standing" "$tmp/probe.log" || grep -q "^status .* ctl_state=0 " "$tmp/probe.log" ||
      fail "stop-flood: the trot did not stop (no 'stop: standing' event, no idle status)"
    not_fallen stop-flood
    echo "ok: stop-flood: the stop arrived in a flood ($(head -n 1 "$tmp/attack.log")), answered '$ans', the trot stopped, the robot stood ($(sim_link cmds_lost) commands lost by hyq-sim)"
    ;;
  interleave)
    start "$url" realtime 5
    wait_grep "$tmp/probe.log" "^event kind=9 .*trot started" 10 || fail "interleave: no trot"
    sleep 0.5
    $attack --lcm "$url" interleave --count 3000 --rate 1000 >"$tmp/attack.log" 2>&1 || fail "interleave: attack failed"
    finish
    [[ $(hal_count foreign) -ge 2900 ]] || fail "interleave: forged states not dropped ($(hal_count foreign))"
    grep -q "^event kind=5 .*hal sim: dropped .* [1-9][0-9]* foreign" "$tmp/probe.log" || fail "interleave: not said"
    not_fallen interleave
    echo "ok: interleave: $(hal_count foreign) forged states of another stream dropped, said, no fall"
    ;;
  torque)
    start "$url" realtime 3
    wait_grep "$tmp/probe.log" "^event kind=9 .*trot started" 10 || fail "torque: no trot"
    $attack --lcm "$url" torque --count 300 --rate 1000 >"$tmp/attack.log" 2>&1 || fail "torque: attack failed"
    finish
    max=$(sed -n 's/^max_tau_nm=//p' "$tmp/attack.log" | tail -n 1)
    awk -v m="$max" 'BEGIN {exit !(m != "" && m <= 152)}' || fail "torque: measured |tau| $max N m > the valve's 150"
    echo "ok: torque: 300 commands of 1e6 N m, the valves gave at most $max N m"
    # the robot is a real-time process where permitted (as hyqctl is), and says which
    rt=$(sim_link rt)
    [[ $rt == "SCHED_FIFO 70"* || $rt == "normal priority: "* ]] ||
      fail "torque: hyq-sim --realtime scheduling: '$rt'"
    grep -q "^hyq-sim: realtime: $rt" "$tmp/sim.err" || fail "hyq-sim did not say its scheduling on stderr"
    echo "ok: hyq-sim --realtime: $rt"
    ;;
  cmd-future)
    start "$url" realtime 4
    wait_grep "$tmp/probe.log" "^event kind=9 .*trot started" 10 || fail "cmd-future: no trot"
    sleep 0.3
    $attack --lcm "$url" cmd-future --count 3 --rate 100 >"$tmp/attack.log" 2>&1 || fail "cmd-future: attack failed"
    finish
    [[ $(sim_link cmds_future) == 3 ]] || fail "cmd-future: hyq-sim did not drop the 3 commands ahead of its states ($(sim_link cmds_future))"
    late=$(sim_link cmds_late)
    (( late < 100 )) || fail "cmd-future: $late genuine commands ignored as late after the forged ones"
    not_fallen cmd-future
    echo "ok: cmd-future: 3 commands answering state 2^62 dropped, $(sim_link cmds) genuine ones taken ($late late), no fall"
    ;;
  sigstop)
    start "$url" realtime 3
    wait_grep "$tmp/probe.log" "^event kind=9 .*trot started" 10 || fail "sigstop: no trot"
    sleep 0.5
    kill -STOP "$ctl"; sleep 0.08; kill -CONT "$ctl"
    finish
    late=$(ctl_val late_wakeups)
    over=$(ctl_val overruns)
    lost=$(hal_count seq_lost)
    skipped=$(hal_count states_skipped)
    # the states that came during the stop: skipped (the newest replaced them) or late if the
    # kernel kept them, lost (seq gaps) if it dropped them; either way the tick after the stop
    # is an overrun
    [[ ${over:-0} -ge 1 && $(( ${late:-0} + ${lost:-0} + ${skipped:-0} )) -ge 1 ]] ||
      fail "sigstop: overruns $over, late wake-ups $late, states lost $lost, skipped $skipped"
    lag=$(sim_link max_safe_lag_ms)
    (( $(sim_link safe_episodes) >= 1 )) || fail "sigstop: the valves never went safe ($(sim_link safe_episodes) episodes)"
    awk -v l="$lag" 'BEGIN {exit !(l != "" && l > 0 && l <= 20.0)}' ||
      fail "sigstop: the valves went safe $lag ms after the last answered state (limit 20 ms)"
    echo "ok: sigstop: 80 ms stop counted: $over overruns, $late late wake-ups, $lost states lost, $skipped skipped; valves safe $lag ms (simulated) after the last answer"
    ;;
  sigkill)
    kill_sim sigkill
    # the stream is lost after safety.stale_timeout_s (50 ms) and as many empty periods; the
    # bound only tells that one timeout rules (the old --lost-after made it 305-310 ms); the
    # figure under load is tools/bench/rt_load.sh's
    limit=$(( ${#RT_ARGS[@]} ? 800 : 250 ))
    awk -v m="$ms" -v l="$limit" 'BEGIN {exit !(m != "" && m >= 50 && m < l)}' ||
      fail "sigkill: the stream lost after '$ms' ms (expected 50 to $limit): $(grep 'event' "$tmp/hyqctl.log" | head -n 3)"
    stop TERM "$ctl"
    [[ $rc == 0 ]] || fail "sigkill: hyqctl exit status $rc after SIGTERM"
    stop TERM "$probe"
    echo "ok: sigkill: hyq-sim killed; the stream lost after $ms ms without a state, then the safe state"
    ;;
  stress-trot) # not in make test: tools/bench/rt_load.sh runs it (60 s, three times)
    with_load stress-trot $(( ${STRESS_S:-60} + 15 ))
    start "$url" realtime "${STRESS_S:-60}"
    finish
    stop TERM "$load"
    not_fallen stress-trot
    [[ $(ctl_val lost_episodes) == 0 ]] || fail "stress-trot: the stream was lost $(ctl_val lost_episodes) times"
    grep -q "^event kind=7 .*safe state:" "$tmp/probe.log" && fail "stress-trot: the controller went safe: $(grep -m1 '^event kind=7' "$tmp/probe.log")"
    echo "ok: stress-trot: ${STRESS_S:-60} s realtime trot under stress-ng --cpu $(nproc): no fall, no lost stream, no safe state; latency p99 $(ctl_val latency_p99_us) us, max $(ctl_val latency_max_us) us; overruns $(ctl_val overruns), late wake-ups $(ctl_val late_wakeups); hyq-sim: $(sim_link rt), commands late $(sim_link cmds_late), valves safe $(sim_link safe_episodes) times"
    ;;
  stress-kill) # not in make test: tools/bench/rt_load.sh runs it (ten times)
    with_load stress-kill 30
    kill_sim stress-kill
    stop TERM "$ctl"; stop TERM "$probe"; stop TERM "$load"
    awk -v m="$ms" 'BEGIN {exit !(m != "" && m <= 60)}' ||
      fail "stress-kill: safe $ms ms after the last state (limit 60 ms)"
    echo "ok: stress-kill: hyq-sim killed under stress-ng --cpu $(nproc): safe $ms ms after the last state"
    ;;
  *) fail "unknown case $c";;
  esac
done
