#!/usr/bin/env bash
# docs/hyqctl.conf is the documented default config: it parses, and printing the config read
# from it gives the file back (so its values are exactly ctl_default_config's).
source "$(dirname "$0")/trial_lib.sh"
need_trial
diff <($RUN "$TRIAL" --config docs/hyqctl.conf --print-config) docs/hyqctl.conf &&
  diff <($RUN "$TRIAL" --print-config) docs/hyqctl.conf && echo "docs/hyqctl.conf: up to date" ||
  exit 1
# Bad config files are refused by name, nothing run (issue 13 probe 14).
ctl=${BIN:-${O:-build}/bin}/hyqctl
tmpc=$(mktemp -d); trap 'rm -rf "$tmpc"' EXIT
out=$($RUN "$ctl" --config "$tmpc" --print-config 2>&1); rc=$?
[[ $rc == 2 && $out == *"not a regular file"* ]] || { echo "FAIL: a directory as config: exit $rc: $out"; exit 1; }
printf 'gait.speed_m_s = 0.1\njctl.qd_filter_s = 0.01\ngait.speed_m_s = 0.2\n' >"$tmpc/dup.conf"
out=$($RUN "$ctl" --config "$tmpc/dup.conf" --print-config 2>&1); rc=$?
[[ $rc == 2 && $out == *"line 3"*"given twice"*"line 1"* ]] || { echo "FAIL: a key twice: exit $rc: $out"; exit 1; }
echo "bad configs refused: a directory, a key given twice"
