#!/usr/bin/env bash
# HIL on vcan: junk floods the joint buses while hyqctl (standing, --cycles 3000) cycles against
# the emulator (tests/can/flood_gen.py, replayed by canplayer; docs/can-bus.md, section 10):
# random ids, lengths and data on vcan0; the protocol's ids of vcan0's boards (NMT, SYNC, EMCY,
# state, command, heartbeat) with random length and data; node 2's state id on its own bus with
# random frames and with well-formed stale ones; node 1's state id on a bus it is not on.
# Junk is what a third party can send without being the master or the node itself: no
# valid NMT or SYNC, no valid fault report of a node on its own bus (those would be obeyed,
# as they must be). No cycle may be missed or split, no board may leave OPERATIONAL, the
# robot must not go safe, and the junk must be counted (unknown, bad length, bad value,
# stale seq, foreign) and dropped. FLOOD_SEED=N repeats a flood (default: a new seed).
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/hil_lib.sh"
hil_guest() {
  start_candump
  start_emu --wd-ms 5000 --gather-ms 1000
  sleep 0.3 # both sockets bound before the first NMT
  "${hyqctl[@]}" --hal "$(hil_url 2000000)" --cycles 3000 >"$outdir/ctl.out" 2>&1 &
  local ctl_pid=$! g1
  sleep 0.3
  # the junk of tests/can/flood_gen.py (written below, on the host, before the guest starts), at
  # its own pace: random ids, lengths and data on vcan0 (no valid NMT/SYNC, no valid fault
  # report of a node on its own bus), node 2's state id on its bus, node 1's state id on vcan2
  canplayer -I "$outdir/flood.log" &
  g1=$!
  wait "$ctl_pid"; echo "hil: hyqctl_exit=$?"
  wait "$g1"; echo "hil: canplayer_exit=$?"
  finish
}
hil_scenario flood "$@"
seed=${FLOOD_SEED:-$(( (RANDOM << 15) | RANDOM ))}
dir=$O/can-hil/flood
mkdir -p "$dir"
python3 tests/can/flood_gen.py "$seed" >"$dir/flood.log" || fail "flood_gen.py"
echo "flood seed $seed (FLOOD_SEED=$seed repeats it)"
failed=0
# The flood, decoded by the C codec: junk as documented, at the ids it must cover.
"$BIN/hyq-canmon" --dump -p 0 -I "$dir/flood.log" >"$dir/flood.dump"
expect "flood: $(wc -l <"$dir/flood.log") frames, no valid NMT or SYNC" \
  '(( $(wc -l <"$dir/flood.log") == 6500 )) && ! grep -q " NMT \| SYNC " "$dir/flood.dump"'
expect "flood: no valid fault report of a node on its own bus (EMCY, a heartbeat or state that is not OPERATIONAL, fault bits)" \
  '! awk "{ n = \$4; sub(/node=/, \"\", n); own = (\$2 == \"vcan\" int((n - 1) * 4 / 12)) }
          own && \$3 == \"EMCY\" { bad = 1 }
          own && \$3 == \"HB\" && \$5 != \"state=2\" { bad = 1 }
          own && \$3 == \"STATE\" { s = \$8; sub(/status=/, \"\", s); s += 0
                                    if (s % 4 != 2 || int(s / 8) % 8 != 0) bad = 1 }
          END { exit !bad }" "$dir/flood.dump"'
expect "flood: >= 80 undecodable frames at each of the NMT, SYNC, EMCY, state, cmd, heartbeat ids of vcan0" \
  '( for p in "0x000" "0x080" "0x08[123]" "0x18[123]" "0x20[123]" "0x70[123]"; do
       (( $(grep -c "vcan0 DROP id=$p " "$dir/flood.dump") >= 80 )) || exit 1; done )'
expect "flood: >= 400 well-formed stale state frames of node 2" \
  '(( $(grep -c "vcan0 STATE node=2 " "$dir/flood.dump") >= 400 ))'
hil_run; rc=$?
(( rc == 77 )) && exit 77 # uml-run said SKIP: why
(( rc == 0 )) || { cat "$dir/ctl.out" "$dir/emu.out"; fail "scenario exit $rc"; }
grep "^hyqctl: result" "$dir/ctl.out"
grep "valve-emu: cycles" "$dir/emu.out"
r=$dir/ctl.out
expect "canplayer sent the flood" '[[ $(guest_val canplayer_exit) == 0 ]]'
expect "all 3000 cycles, none missed, a tick on each (no timeout)" \
  '(( $(sc_val cycles) == 3000 && $(sc_val missed_cycles) == 0 && $(ctl_result "$r" ticks) == 3000 ))'
expect "hyqctl stopped by itself at --cycles 3000, exit 0" \
  '[[ $(guest_val hyqctl_exit) == 0 && $(ctl_result "$r" stop) == cycles ]]'
expect "no safe state: not the backend's, not ctl's (the only one is the end's)" \
  '(( $(sc_val safe_latched) == 0 )) && [[ $(grep "event 7:" "$r") == *"--cycles 3000 done"* ]] && (( $(grep -c "event 7:" "$r") == 1 ))'
expect "junk counted by the backend (malformed: unknown id, bad length, bad value; foreign; stale seq)" \
  '(( $(ctl_result "$r" hal.malformed) > 100 && $(ctl_result "$r" hal.states_dropped) > 100 && $(sc_val seq_errors) > 100 ))'
expect "junk counted by the emulator, bad commands refused" \
  '(( $(emu_val unknown) > 0 && $(emu_val bad_len) > 0 && $(emu_val refused) > 0 ))'
expect "emulator stepped 3000 cycles, none split, no watchdog trip" \
  '(( $(emu_val cycles) == 3000 && $(emu_val partial) == 0 && $(emu_val wd_trips) == 0 ))'
expect "no board left OPERATIONAL before the HAL closed (12 exits, all at close)" \
  '(( $(emu_val left_operational) == 12 ))'
"$BIN/hyq-canmon" -p 0 -I "$dir/bus.log" | tail -n1
exit "$failed"
