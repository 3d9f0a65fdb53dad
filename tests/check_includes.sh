#!/usr/bin/env bash
# The dependency rules of docs/architecture.md (tools/include_rules.py) hold over every #include
# of the tree, and the checker is not blind: on a copy of the tree with one wrong-way include
# added (the sim rig including the controller, firmware including LCM, ...) it must fail and
# name that file and line; on the unchanged copy it must pass; with a rule widened against NEVER
# (lcm_types/ into hal/) it must still refuse. About 3 s of CPU (23 runs of the checker; 3-9 s
# of wall time on the loaded 2-core build machine).
. "$(dirname "$0")/lib/check.sh"
cd "$(dirname "$0")/.."
rules=tools/include_rules.py

out=$(python3 "$rules" .) || { echo "$out"; fail "the tree breaks the include rules"; }
echo "$out" | tail -n 1

# The copy: the source folders only (no build/, no .git).
mkdir -p "$tmp/tree"
cp -r firmware hal lcm_types robot sim_rig tools tests "$tmp/tree/"
python3 "$rules" "$tmp/tree" >/dev/null || fail "the unchanged copy does not pass"

# wrong FILE INCLUDE [EXPECTED]: appends the include to FILE (created if missing) in the copy;
# the checker must exit 1 and name FILE at that line (or say EXPECTED about FILE); then FILE is
# put back, so that each case has exactly one wrong include.
n=0
wrong() {
  local file=$1 inc=$2 t=$tmp/tree
  n=$((n + 1))
  local saved=$tmp/saved
  rm -f "$saved"
  [[ -f $t/$file ]] && cp "$t/$file" "$saved"
  mkdir -p "$(dirname "$t/$file")"
  echo "#include $inc" >>"$t/$file"
  local line res rc=0
  line=$(wc -l <"$t/$file")
  res=$(python3 "$rules" "$t") || rc=$?
  if [[ -f $saved ]]; then cp "$saved" "$t/$file"; else rm -f "$t/$file"; fi
  [[ $rc == 1 ]] || fail "$file with #include $inc: the checker exited $rc, not 1"
  local want=${3:-"$file:$line: #include $inc"}
  grep -qF "$want" <<<"$res" || fail "$file with #include $inc not named: $res"
  [[ $(grep -c ': ' <<<"$res") == 2 ]] || fail "$file with #include $inc: more than one error: $res"
  echo "refused as it should: $(grep -F "$want" <<<"$res")"
}
wrong sim_rig/sim.cc '"firmware/ctl.h"'                 # the rig depends on the controller
wrong sim_rig/hyq_sim_main.cc '"hal/sim/hal_sim.h"'     # the rig uses the HAL
wrong hal/sim/hal_sim.c '"firmware/ctl.h"'              # the HAL depends on the controller
wrong hal/socketcan/socketcan.c '"hal/sim/hal_sim.h"'   # a backend reaches into another
wrong hal/hal.c '"sim_rig/valve_emu/valve_emu.h"'       # the HAL includes the emulator
wrong sim_rig/valve_emu/valve_emu.c '<lcm/lcm.h>'       # the emulated boards speak LCM
wrong hal/hal.h '<lcm/lcm.h>'                           # the contract carries a transport
wrong hal/canbus/canbus.c '"hal/socketcan/sc_url.h"'    # the codec needs the backend
wrong hal/canbus/canbus.c '<linux/can.h>'               # the pure codec touches SocketCAN
wrong firmware/kin.c '"firmware/app/loop.h"'            # a module depends on the program
wrong firmware/kin.c '<lcm/lcm.h>'                      # a module sees LCM
wrong firmware/kin.c '"hyq_robot_state_t.h"'            # ... or an LCM type
wrong firmware/app/loop.c '"hal/sim/hal_sim.h"'         # the loop knows a backend
wrong robot/hyq_model.c '"hal/hal.h"'                   # the description needs the HAL
wrong robot/hyq_io.h '"lcm_types/hyq_msg.h"'            # ... or the messages
wrong robot/hyq_urdf.c '"firmware/dyn.h"'               # the URDF table needs the controller
wrong lcm_types/hyq_msg.c '"firmware/ctl.h"'            # the messages need the controller
wrong lcm_types/hyq_msg.h '"hal/hal.h"'                 # the messages need the HAL
wrong lcm_types/hyq_msg.c '"robot/../hal/hal.h"'       # ... through a path that looks like robot/
wrong newfolder/x.c '"firmware/ctl.h"' "newfolder/x.c: in no rule's folder" # needs a rule
python3 "$rules" "$tmp/tree" >/dev/null || fail "the copy, put back, does not pass"

# NEVER holds apart from the rules: with the lcm_types rule widened to allow hal/ (a copy of the
# checker), the checker says the rule is wrong, and an include of hal/ from lcm_types/ is still
# refused, by NEVER.
sed 's|("lcm_types/", {"project": \["lcm_types/", "robot/"\]|("lcm_types/", {"project": ["lcm_types/", "robot/", "hal/"]|' \
  "$rules" >"$tmp/wide_rules.py"
cmp -s "$rules" "$tmp/wide_rules.py" && fail "could not widen the lcm_types rule in a copy of $rules"
echo '#include "hal/hal.h"' >>"$tmp/tree/lcm_types/hyq_msg.c"
rc=0; res=$(python3 "$tmp/wide_rules.py" "$tmp/tree") || rc=$?
[[ $rc == 1 ]] || fail "widened rules: the checker exited $rc, not 1"
grep -qF "rule lcm_types/ allows hal/, which NEVER forbids" <<<"$res" ||
  fail "widened rules: the widened rule was not named: $res"
grep -qF "lcm_types/hyq_msg.c:$(wc -l <"$tmp/tree/lcm_types/hyq_msg.c"): #include \"hal/hal.h\": never: " <<<"$res" ||
  fail "widened rules: lcm_types including hal/ was not refused by NEVER: $res"
echo "refused as it should, the rule widened: $(grep -F ": never: " <<<"$res")"
ok "include rules hold; $n wrong-way includes refused"
