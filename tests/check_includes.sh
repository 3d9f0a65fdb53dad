#!/usr/bin/env bash
# The dependency rules of docs/architecture.md (tools/include_rules.py) hold over every #include
# of the tree, and the checker is not blind: on a copy of the tree with one wrong-way include
# added (the sim rig including the controller, firmware including LCM, ...) it must fail and
# name that file and line; on the unchanged copy it must pass. About 2 s of CPU (16 runs of the
# checker; 3-7 s of wall time on the loaded 2-core build machine).
. "$(dirname "$0")/lib/check.sh"
cd "$(dirname "$0")/.."
rules=tools/include_rules.py

out=$(python3 "$rules" .) || { echo "$out"; fail "the tree breaks the include rules"; }
echo "$out" | tail -n 1

# The copy: the source folders only (no build/, no .git).
mkdir -p "$tmp/tree"
cp -r firmware hal lcm_types sim_rig tools tests "$tmp/tree/"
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
wrong hal/hal.c '"hal/valve_emu/valve_emu.h"'           # the HAL includes the emulator
wrong hal/canbus/canbus.c '"hal/socketcan/sc_url.h"'    # the codec needs the backend
wrong hal/canbus/canbus.c '<linux/can.h>'               # the pure codec touches SocketCAN
wrong firmware/kin.c '"firmware/app/loop.h"'            # a module depends on the program
wrong firmware/kin.c '<lcm/lcm.h>'                      # a module sees LCM
wrong firmware/kin.c '"hyq_robot_state_t.h"'            # ... or an LCM type
wrong firmware/app/loop.c '"hal/sim/hal_sim.h"'         # the loop knows a backend
wrong hal/hyq_model.c '"hal/hal.h"'                     # the description needs the HAL
wrong lcm_types/hyq_msg.c '"firmware/ctl.h"'            # the messages need the controller
wrong newfolder/x.c '"firmware/ctl.h"' "newfolder/x.c: in no rule's folder" # needs a rule
python3 "$rules" "$tmp/tree" >/dev/null || fail "the copy, put back, does not pass"
ok "include rules hold; $n wrong-way includes refused"
