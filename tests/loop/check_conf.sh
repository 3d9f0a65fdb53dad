#!/usr/bin/env bash
# docs/hyqctl.conf is the documented default config: it parses, and printing the config read
# from it gives the file back (so its values are exactly ctl_default_config's).
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/trial_lib.sh"
need_trial
diff <($RUN "$TRIAL" --config docs/hyqctl.conf --print-config) docs/hyqctl.conf &&
  diff <($RUN "$TRIAL" --print-config) docs/hyqctl.conf || fail "docs/hyqctl.conf is not the default config"
ok "docs/hyqctl.conf: up to date"
# Bad config files are refused (exit 2, nothing printed) by name: the path, and for a key given
# twice the key and both lines (issue 13 probe 14).
ctl=$BIN/hyqctl
# refused WHAT WANT... -- ARGS...: hyqctl ARGS exits 2, prints no config, and its stderr holds
# every WANT.
refused() {
  local what=$1 w rc=0; shift
  local want=()
  while [[ $1 != -- ]]; do want+=("$1"); shift; done; shift
  $RUN "$ctl" "$@" >"$tmp/out" 2>"$tmp/err" || rc=$?
  [[ $rc == 2 && ! -s $tmp/out ]] || fail "$what: exit $rc, stdout $(wc -c <"$tmp/out") bytes: $(cat "$tmp/err")"
  for w in "${want[@]}"; do
    grep -qF -- "$w" "$tmp/err" || fail "$what: the message does not name '$w': $(cat "$tmp/err")"
  done
  ok "$what refused: $(cat "$tmp/err")"
}
mkdir "$tmp/dir.conf"
refused "a directory as config" "$tmp/dir.conf:" -- --config "$tmp/dir.conf" --print-config
printf 'gait.speed_m_s = 0.1\njctl.qd_filter_s = 0.01\ngait.speed_m_s = 0.2\n' >"$tmp/dup.conf"
refused "a key twice" "$tmp/dup.conf: line 3:" "gait.speed_m_s" "line 1" -- --config "$tmp/dup.conf" --print-config
# A FIFO: refused at once, not opened for reading (that blocks until a writer comes: hyqctl hung,
# issue 27); 5 s is plenty.
mkfifo "$tmp/fifo.conf"
ctl=timeout
refused "a FIFO as config" "$tmp/fifo.conf:" "not a regular file" -- 5 "$BIN/hyqctl" --config "$tmp/fifo.conf" --print-config
ctl=$BIN/hyqctl
printf 'gait.speed_m_s = 0x1p-3\n' >"$tmp/hex.conf"
refused "a hex float" "line 1:" "gait.speed_m_s" "a decimal number" -- --config "$tmp/hex.conf" --print-config
