#!/usr/bin/env bash
# hyq-sim over LCM: --lockstep with a tiny PD client (hyq-sim-pdclient) for 1 s of sim time;
# the last stdout line must be the JSON result (parsed), the robot standing, and a second run
# with the same seed must give the same result (wall time aside), reflex events heard on
# HYQ_EVENT counted; --realtime for 0.3 s must take 0.3 s of wall time. Then a client that stalls
# for 0.6 s: hyq-sim must go safe, free-run, take the client back and still finish.
# Run from the top with BIN set (run-checks.sh does); exit 0 pass, 77 skip, else fail.
. "$(dirname "$0")/../lib/check.sh"
need hyq-sim hyq-sim-pdclient
need_cmd "Debian: python3" python3
# A port of its own so that parallel checks on this host do not hear each other.
port=$((7700 + RANDOM % 250))
url="udpm://239.255.76.67:$port?ttl=0"

run() { # run NAME SIM_ARGS... -- CLIENT_ARGS...
  local name=$1; shift
  local sim_args=() cl_args=()
  while [[ $1 != -- ]]; do sim_args+=("$1"); shift; done; shift
  cl_args=("$@")
  "$HELPERS/hyq-sim-pdclient" --lcm "$url" "${cl_args[@]}" 2>"$tmp/$name.client" &
  local cpid=$!
  timeout 60 "$BIN/hyq-sim" --lcm "$url" "${sim_args[@]}" >"$tmp/$name.out" 2>"$tmp/$name.err"
  local rc=$?
  wait "$cpid"; local crc=$?
  if grep -q "cannot create LCM" "$tmp/$name.err"; then
    skip "LCM udpm unusable here: $(cat "$tmp/$name.err")"
  fi
  (( rc == 0 )) || { cat "$tmp/$name.err"; fail "hyq-sim ($name) exit $rc"; }
  (( crc == 0 )) || { cat "$tmp/$name.client"; fail "pd client ($name) exit $crc"; }
}

run a --lockstep --duration 1 --seed 3 -- --until 1.0 --fake-reflex 3
run b --lockstep --duration 1 --seed 3 -- --until 1.0 --fake-reflex 3
run rt --realtime --duration 0.3 --no-noise -- --until 0.3
run stall --lockstep --duration 2 --seed 3 --cmd-timeout 0.2 -- --until 2.0 --stall-at 0.5 --stall-for 0.6

python3 - "$tmp" <<'PY' || fail "hyq-sim's results (above)"
import json, sys
tmp = sys.argv[1]
def last_json(name):
    lines = open(f"{tmp}/{name}.out").read().strip().splitlines()
    return json.loads(lines[-1])
a, b, s, rt = last_json("a"), last_json("b"), last_json("stall"), last_json("rt")
need = ["success", "fell", "feet_on_platform", "reflex_triggers", "shank_contacts",
        "max_abs_pitch_deg", "max_abs_roll_deg", "distance_m", "sim_time_s", "wall_time_s"]
missing = [k for k in need if k not in a]
assert not missing, f"fields missing: {missing}"
assert abs(a["sim_time_s"] - 1.0) < 1e-6, a["sim_time_s"]
assert a["success"] is True and a["fell"] is False, a
assert a["feet_on_platform"] == 0 and a["shank_contacts"] == 0, a
assert a["reflex_triggers"] == 3, a  # the client's fake KIND_REFLEX_START events
assert abs(rt["sim_time_s"] - 0.3) < 1e-6 and rt["wall_time_s"] >= 0.29, rt
assert rt["success"] is True, rt
assert a["max_abs_pitch_deg"] < 2.0 and a["max_abs_roll_deg"] < 2.0, a
assert abs(a["distance_m"]) < 0.01, a
assert 0.0 <= a["start_x_m"] < 0.05, a  # seeded start offset within the default span
for d in (a, b):
    d.pop("wall_time_s"); d.pop("link")  # the wall clock; how the commands came over UDP
assert a == b, f"same seed, different results:\n{a}\n{b}"
assert abs(s["sim_time_s"] - 2.0) < 1e-6, s
# the stalled client: the simulator went safe and free-running, and took the client back
assert s["link"]["free_runs"] >= 1 and s["link"]["rejoins"] >= 1, s["link"]
print(f"lockstep 1 s: wall {last_json('a')['wall_time_s']:.3f} s, pitch {a['max_abs_pitch_deg']:.3f} deg;"
      f" stalled client: wall {s['wall_time_s']:.3f} s, fell {s['fell']}")
PY
ok "hyq-sim LCM check (the stalled run went safe, free-running, and came back)"
