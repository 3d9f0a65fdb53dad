#!/usr/bin/env bash
# Fuzzes the joint-bus decoder, log parser and board state machine with libFuzzer under
# ASan+UBSan: FUZZ_RUNS inputs (default 1000000), no crash, no failed property.
. "$(dirname "$0")/../lib/check.sh"
set -eo pipefail
runs=${FUZZ_RUNS:-1000000}
need_cmd "Debian: clang" clang
out=$O/can-fuzz
mkdir -p "$out/corpus"
bin=$out/fuzz_canbus
clang -std=c11 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
  -I. -D_DEFAULT_SOURCE tests/can/fuzz_canbus.c hal/canbus/canbus.c sim_rig/valve_emu/valve_node.c \
  -o "$bin" -lm 2>"$out/build.log" || {
  if grep -q "libclang_rt.fuzzer\|cannot find.*fuzzer" "$out/build.log"; then
    skip "libFuzzer runtime missing (libclang-rt-14-dev)"; fi
  cat "$out/build.log"; fail "the fuzzer does not build"; }
# Seeds: one valid frame of each kind and a log line, so the fuzzer starts past the checks.
printf '\x00\x81\x01\x08\x10\x27\x00\x00\x00\x00\x02\x05' >"$out/corpus/state"
printf '\x00\x01\x02\x03\x05\x10\x00' >"$out/corpus/cmd"
printf '\x00\x00\x00\x02\x01\x00' >"$out/corpus/nmt"
printf '\x00\x8d\x01\x08\x00\x10\x00\x00\x00\x00\x02\x05' >"$out/corpus/imu_quat"
printf '\x00\x8d\x03\x07\x10\x00\x00\x00\x51\x03\x05' >"$out/corpus/imu_acc"
printf '\x01(1700000000.000001) vcan0 181#1027000000000205' >"$out/corpus/log"
start=$(date +%s.%N)
"$bin" -runs="$runs" -max_len=128 -print_final_stats=1 "$out/corpus" >"$out/fuzz.log" 2>&1 || {
  tail -n 40 "$out/fuzz.log"; fail "fuzzer found a crash or a failed property"; }
dt=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", b - a}')
execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$out/fuzz.log")
echo "fuzz: $execs inputs in $dt s, no crash ($(grep -o 'cov: [0-9]*' "$out/fuzz.log" | tail -n1))"
(( execs >= runs )) || fail "only $execs inputs ran"
