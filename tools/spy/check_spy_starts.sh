#!/usr/bin/env bash
# make spy's launcher really starts lcm-spy on Java 17 (Debian's script does not) and finds
# all our types: run it under a virtual X server for a few seconds.
. "$(dirname "$0")/../../tests/lib/check.sh"
need_cmd "Debian: xvfb" xvfb-run
log=$tmp/spy.out
port=$((20000 + RANDOM % 20000))
timeout 8 xvfb-run -a tools/spy/spy.sh "udpm://239.255.76.67:$port?ttl=0" > "$log" 2>&1
rc=$?
cat "$log" | grep -v '^ClassDiscoverer\|^  ' | head -20
# timeout's 124 means spy was still running after 8 s: it started and stayed up.
[ $rc -eq 124 ] || fail "lcm-spy exited early with $rc"
n=$(ls lcm_types/*.lcm | wc -l)
# (lcm-spy's own words: it has no other way to say what it loaded)
grep -q "Found $n LCM types" "$log" || fail "lcm-spy did not report $n types"
