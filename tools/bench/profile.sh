#!/usr/bin/env bash
# Where the time of a closed-loop tick goes (make profile; also part of make bench):
#  1. callgrind on a short hyq-trial (PROFILE_DURATION s, default 3: 1 s standing, 2 s trotting
#     toward the 11 cm platform): instruction counts per part (repeatable on a shared machine);
#  2. if perf can sample here (perf record -e cpu-clock), the wall-time split of the full demo
#     trial, the kernel included (callgrind does not see system calls).
#     A second callgrind run 2 s longer gives the allocator calls per tick in steady state, for
#     either transport (mem, the default; lcm, as --log runs).
# Files in $O/profile/. Needs valgrind (Debian package valgrind) and, for 2, perf
# (linux-perf); either missing: that part says so and is skipped.
set -u
O=${O:-build}
BIN=${BIN:-$O/bin}
here=$(cd "$(dirname "$0")" && pwd)
out=$O/profile
mkdir -p "$out"
dur=${PROFILE_DURATION:-3}
trial=("$BIN/hyq-trial" --quiet --seed 6)
# Time per tick of an unprofiled demo trial, for the estimates: CPU time (user + system, start-up
# included), which other jobs on a shared machine disturb less than the wall clock.
us_step=$(/usr/bin/python3 - "${trial[@]}" <<'PY'
import json, resource, subprocess, sys
p = subprocess.run(sys.argv[1:], stdout=subprocess.PIPE, text=True, check=True)
r = resource.getrusage(resource.RUSAGE_CHILDREN)
d = json.loads(p.stdout.strip().splitlines()[-1])
cpu = r.ru_utime + r.ru_stime
sys.stderr.write("profile: unprofiled demo trial: %.1f us CPU, %.1f us wall per 1 ms tick\n" % (
    1e3 * cpu / d["sim_time_s"], 1e3 * d["wall_time_s"] / d["sim_time_s"]))
print("%.3f" % (1e3 * cpu / d["sim_time_s"]))
PY
) || { echo "profile: hyq-trial failed"; exit 1; }
# cg NAME DURATION [OPTIONS]: callgrind on the trial into $out/NAME.out; prints its tick count.
cg() {
  local name=$1 d=$2; shift 2
  valgrind --tool=callgrind --callgrind-out-file="$out/$name.out" \
    "${trial[@]}" --duration "$d" "$@" >"$out/$name.json" 2>>"$out/callgrind.log" || return 1
  /usr/bin/python3 -c 'import json,sys; print(round(json.loads(open(sys.argv[1]).read().splitlines()[-1])["sim_time_s"] * 1000))' "$out/$name.json"
}
if command -v valgrind >/dev/null; then
  t0=$SECONDS
  : >"$out/callgrind.log"
  steps=$(cg callgrind "$dur") || { echo "profile: callgrind run failed, see $out/callgrind.log"; exit 1; }
  echo "profile: callgrind, hyq-trial --duration $dur ($((SECONDS - t0)) s), $out/callgrind.out"
  /usr/bin/python3 "$here/cg_split.py" "$out/callgrind.out" "$steps" "$us_step"
  # Allocations in steady state: the same trial 2 s longer, the call counts' difference; on
  # both transports (the mem backend's default, and LCM as --log runs it: memq's buffers).
  steps_long=$(cg callgrind-long "$((dur + 2))") &&
    steps_lcm=$(cg callgrind-lcm "$dur" --transport lcm) &&
    steps_lcm_long=$(cg callgrind-lcm-long "$((dur + 2))" --transport lcm) ||
    { echo "profile: callgrind (allocation runs) failed, see $out/callgrind.log"; exit 1; }
  echo "profile: allocations, --transport mem (the default):"
  /usr/bin/python3 "$here/cg_split.py" --heap "$out/callgrind.out" "$steps" \
    "$out/callgrind-long.out" "$steps_long"
  echo "profile: allocations, --transport lcm (as with --log):"
  /usr/bin/python3 "$here/cg_split.py" --heap "$out/callgrind-lcm.out" "$steps_lcm" \
    "$out/callgrind-lcm-long.out" "$steps_lcm_long"
else
  echo "profile: SKIP callgrind: valgrind not installed (apt-get install valgrind)"
fi
if command -v perf >/dev/null && perf record -q -e cpu-clock -o /dev/null true >/dev/null 2>&1; then
  t0=$SECONDS
  if perf record -q -F 4000 -e cpu-clock --call-graph dwarf,16384 -o "$out/perf.data" \
       "${trial[@]}" >"$out/perf.json" 2>"$out/perf.log"; then
    echo "profile: perf, the whole demo trial ($((SECONDS - t0)) s), $out/perf.data"
    perf script -F ip,sym,dso -i "$out/perf.data" 2>/dev/null | /usr/bin/python3 "$here/perf_split.py" "$us_step"
  else
    echo "profile: perf record failed, see $out/perf.log"
  fi
else
  echo "profile: SKIP perf: perf missing or not allowed to sample here"
fi
