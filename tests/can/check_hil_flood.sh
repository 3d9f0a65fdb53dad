#!/usr/bin/env bash
# HIL on vcan: junk floods the joint buses while hyqctl (standing, --cycles 3000) cycles against
# the emulator
# (tests/can/flood_gen.py, replayed by canplayer; docs/can-bus.md, section 10): random ids,
# lengths and data on vcan0; the protocol's ids of vcan0's boards (NMT, SYNC, EMCY, state,
# command, heartbeat) with random length and data; node 2's state id on its own bus with
# random frames and with well-formed stale ones; node 1's state id on a bus it is not on.
# Junk is what a third party can send without being the master or the node itself: no
# valid NMT or SYNC, no valid fault report of a node on its own bus (those would be obeyed,
# as they must be). No cycle may be missed or split, no board may leave OPERATIONAL, the
# robot must not go safe, and the junk must be counted (unknown, bad length, bad value,
# stale seq, foreign) and dropped. FLOOD_SEED=N repeats a flood (default: a new seed).
set -u
. tests/can/hil_common.sh
seed=${FLOOD_SEED:-$(( (RANDOM << 15) | RANDOM ))}
dir=$O/can-hil/flood
mkdir -p "$dir"
python3 tests/can/flood_gen.py "$seed" >"$dir/flood.log" || { echo "FAIL: flood_gen.py"; exit 1; }
echo "flood seed $seed (FLOOD_SEED=$seed repeats it)"
failed=0
# The flood, decoded by the C codec: junk as documented, at the ids it must cover.
"$BIN/hyq-canmon" --dump -p 0 -I "$dir/flood.log" >"$dir/flood.dump"
expect "flood: $(wc -l <"$dir/flood.log") frames, no valid NMT or SYNC" \
  '(( $(wc -l <"$dir/flood.log") == 6500 )) && ! grep -q " NMT \| SYNC " "$dir/flood.dump"'
expect "flood: no valid fault report of a node on its own bus (EMCY, FAULT heartbeat, faulty state)" \
  '! awk "{ n = \$4; sub(/node=/, \"\", n); own = (\$2 == \"vcan\" int((n - 1) * 4 / 12)) }
          own && \$3 == \"EMCY\" { bad = 1 }
          own && \$3 == \"HB\" && \$5 == \"state=3\" { bad = 1 }
          own && \$3 == \"STATE\" { s = \$8; sub(/status=/, \"\", s); s += 0
                                    if (s % 4 == 3 || int(s / 8) % 8 != 0) bad = 1 }
          END { exit !bad }" "$dir/flood.dump"'
expect "flood: >= 80 undecodable frames at each of the NMT, SYNC, EMCY, state, cmd, heartbeat ids of vcan0" \
  '( for p in "0x000" "0x080" "0x08[123]" "0x18[123]" "0x20[123]" "0x70[123]"; do
       (( $(grep -c "vcan0 DROP id=$p " "$dir/flood.dump") >= 80 )) || exit 1; done )'
expect "flood: >= 400 well-formed stale state frames of node 2" \
  '(( $(grep -c "vcan0 STATE node=2 " "$dir/flood.dump") >= 400 ))'
hil_run flood; rc=$?
(( rc == 77 )) && exit 77
(( rc == 0 )) || { echo "FAIL: scenario exit $rc"; cat "$dir/ctl.out" "$dir/emu.out"; exit 1; }
grep "ticks\|hal socketcan" "$dir/ctl.out"
grep "valve-emu: cycles" "$dir/emu.out"
expect "canplayer sent the flood" 'grep -q "canplayer exit 0" "$dir/guest.out"'
expect "all 3000 cycles, none missed, a tick on each (no timeout)" \
  '(( $(hal_val cycles) == 3000 && $(hal_val missed_cycles) == 0 && $(ticks) == 3000 ))'
expect "no safe state: not the backend's, not ctl's (the only one is the end's)" \
  '(( $(hal_val safe_latched) == 0 )) && [[ $(grep "event 7:" "$dir/ctl.out") == *"--cycles 3000 done"* ]] && (( $(grep -c "event 7:" "$dir/ctl.out") == 1 ))'
expect "junk counted by the backend" \
  '(( $(hal_val decode_unknown_id) + $(hal_val decode_bad_len) + $(hal_val decode_bad_value) > 100 && $(hal_val foreign) > 100 && $(hal_val seq_errors) > 100 ))'
expect "junk counted by the emulator, bad commands refused" \
  'grep -q "unknown [1-9][0-9]* bad_len [1-9][0-9]* .* refused [1-9][0-9]* " "$dir/emu.out"'
expect "emulator stepped 3000 cycles, none split, no watchdog trip" \
  'grep -q "cycles 3000 partial 0 .* wd_trips 0 " "$dir/emu.out"'
expect "no board left OPERATIONAL before the HAL closed (12 exits, all at close)" \
  'grep -Eq " left_operational 12( |$)" "$dir/emu.out"'
"$BIN/hyq-canmon" -p 0 -I "$dir/bus.log" | tail -n1
exit "$failed"
