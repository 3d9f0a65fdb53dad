# Sourced by the check_hil_*.sh scripts (host side): runs a scenario of hil_scenario.sh under
# tools/can/uml-run.sh and offers small graders. Needs O (default build); BIN = $O/bin.
O=${O:-build}
BIN=${BIN:-$O/bin}
export O BIN

hil_run() { # scenario -> sets $dir; returns the guest's status (77: skip)
  local name=$1
  dir=$O/can-hil/$name
  mkdir -p "$dir"
  for b in "$BIN/valve-emu" "$O/tests/helpers/hyq-canhal" "$BIN/hyq-canmon"; do
    [[ -x $b ]] || { echo "FAIL: $b not built"; return 1; }
  done
  local rc=0
  tools/can/uml-run.sh -n 5 -t 240 -o "$dir/guest.out" -- \
    bash tests/can/hil_scenario.sh "$name" "$dir" || rc=$?
  (( rc == 77 )) && { cat "$dir/guest.out" 2>/dev/null; return 77; }
  cat "$dir/guest.out"
  grep -h "uml-run:" "$dir/guest.out.console" 2>/dev/null || true
  return "$rc"
}

# key=value from the last line of hal.out
hal_val() { tail -n1 "$dir/hal.out" | tr ' ' '\n' | sed -n "s/^$1=//p"; }

expect() { # description, shell test
  if eval "$2"; then echo "ok: $1"; else echo "FAIL: $1 ($2)"; failed=1; fi
}
