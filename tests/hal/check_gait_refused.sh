#!/usr/bin/env bash
# Refused operator commands: speed 5 m/s, a NaN step height and a start while trotting, sent with
# hyq-gait to a running hyqctl (sim backend, fake lockstep robot), each give a KIND_CMD_REFUSED
# event naming the field (seen by the probe and by hyq-gait --wait, exit 1), and the gait stays as
# it was (HYQ_STATUS); an accepted command after them (reflex off, exit 0) shows the path works.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/lcm_loop.sh"
need hyqctl hyq-gait hyq-lcm-probe
url=$(pick_url)
need_udpm "$url"
start_loop --autostart --config "$conf"
# ask ARGS...: one command with --wait; the controller's answer in $out, hyq-gait's status in $grc.
ask() { grc=0; out=$($RUN "$BIN/hyq-gait" "$@" --lcm "$url" --wait) || grc=$?; }
ask set --speed 5
[[ $grc == 1 && $out == "refused: "*speed_m_s* ]] || fail "speed 5: hyq-gait said '$out' ($grc)"
wait_grep "$tmp/probe.log" "^event kind=6 code=1 .*speed_m_s" 5 || fail "no refusal of speed 5"
ask set --step-height nan
[[ $grc == 1 && $out == "refused: "*step_height_m* ]] || fail "NaN Hs: hyq-gait said '$out' ($grc)"
wait_grep "$tmp/probe.log" "^event kind=6 code=2 .*step_height_m" 5 || fail "no refusal of NaN Hs"
ask start
[[ $grc == 1 && $out == "refused: "*start* ]] || fail "start: hyq-gait said '$out' ($grc)"
wait_grep "$tmp/probe.log" "^event kind=6 .*start" 5 || fail "no refusal of start while trotting"
ask set --reflex off
[[ $grc == 0 && $out == "accepted: "* ]] || fail "reflex off: hyq-gait said '$out' ($grc)"
wait_grep "$tmp/probe.log" "^event kind=8 code=16 " 5 || fail "reflex off not accepted (GAIT_CHANGED, code SET_REFLEX)"
sleep 0.2 # a few more status messages after the last change
stop TERM "$ctl"
[[ $rc == 0 ]] || fail "hyqctl exit status $rc after SIGTERM"
stop TERM "$probe"
s=$tmp/probe.log
[[ $(grep -c '^event kind=6 ' "$s") == 3 ]] || fail "expected 3 CMD_REFUSED events"
[[ $(kv "$s" n status) -gt 100 ]] || fail "too few HYQ_STATUS messages"
[[ $(kv "$s" running status) == 1 ]] || fail "gait no longer running"
[[ $(kv "$s" speed status) == 0.1 ]] || fail "speed changed: $(kv "$s" speed status)"
[[ $(kv "$s" step_height status) == 0.09 ]] || fail "step height changed"
[[ $(kv "$s" reflex status) == 0 ]] || fail "accepted reflex off not applied"
echo "ok: 3 commands refused with reasons, gait unchanged (0.1 m/s, Hs 0.09 m), reflex off applied"
grep '^event kind=6 ' "$s"
