#!/usr/bin/env bash
# HIL on vcan: cangen floods the joint buses while the HAL cycles against the emulator:
# random ids/lengths/data on vcan0, node 2's state id with random length/data on its own bus,
# node 1's state id on a bus it is not on. No cycle may be missed; the junk must be counted
# (unknown, bad length, bad value, stale seq, foreign) and dropped.
set -u
. tests/can/hil_common.sh
hil_run flood; rc=$?
(( rc == 77 )) && exit 77
(( rc == 0 )) || { echo "FAIL: scenario exit $rc"; cat "$dir/hal.out" "$dir/emu.out"; exit 1; }
failed=0
tail -n1 "$dir/hal.out"
expect "all 3000 cycles, none missed, no timeout" \
  '(( $(hal_val cycles) == 3000 && $(hal_val missed) == 0 && $(hal_val timeouts) == 0 ))'
expect "no safe state" '(( $(hal_val safe) == 0 ))'
expect "junk counted by the backend" \
  '(( $(hal_val unknown) + $(hal_val bad_len) + $(hal_val bad_value) > 100 && $(hal_val foreign) > 100 && $(hal_val seq_errors) > 100 ))'
expect "junk counted by the emulator" \
  'grep -q "unknown [1-9][0-9]* bad_len [1-9][0-9]*" "$dir/emu.out"'
"$BIN/hyq-canmon" -e 0 -l "$dir/bus.log" | tail -n1
exit "$failed"
