#!/usr/bin/env bash
# Issue 13, probe 3: LCM URLs the project does not support are refused by every program with a
# clear error (exit 2) before liblcm sees them; before, `--hal sim://tcpq://127.0.0.1:1` and
# `--lcm tcpq://...` aborted in liblcm (FD_SET(-1), SIGABRT). Also: $LCM_DEFAULT_URL is honoured
# when no URL is given (checked the same way), and the project's liblcm itself returns an error
# where Debian's aborts (a bare subscriber on tcpq:// with no server; reported, not failed on).
# About 2 s.
. "$(dirname "$0")/../lib/check.sh"
. "$(dirname "$0")/../hal/lcm_loop.sh"
need hyqctl hyq-sim hyq-gait hyq-lcm-rx
url=$(pick_url)

# refused WANT... -- CMD...: exits 2, and the first line of its message names every WANT (the
# option or variable, the URL, its bad part: fixed strings).
refused() {
  local want=() w rc=0
  while [[ $1 != -- ]]; do want+=("$1"); shift; done; shift
  timeout 10 "$@" >"$tmp/out.log" 2>&1 || rc=$?
  [[ $rc == 2 ]] || fail "'$*': exit $rc, expected 2 (usage): $(head -n 3 "$tmp/out.log")"
  for w in "${want[@]}"; do
    head -n 1 "$tmp/out.log" | grep -qF -- "$w" || fail "'$*': the message does not name \"$w\": $(head -n 1 "$tmp/out.log")"
  done
  n=$((n + 1))
}
n=0
tcpq="tcpq://127.0.0.1:1"
refused "--hal" "'$tcpq'" "'tcpq://'" -- "$BIN/hyqctl" --hal "sim://$tcpq" --no-rt --duration 1
refused "--lcm" "'$tcpq'" "'tcpq://'" -- "$BIN/hyqctl" --hal sim:// --lcm "$tcpq" --no-rt --duration 1
refused "'$tcpq'" "'tcpq://'" -- "$BIN/hyq-sim" --lcm "$tcpq" --duration 0.1 --quiet
refused "'$tcpq'" "'tcpq://'" -- "$BIN/hyq-gait" --lcm "$tcpq" stop
refused "'mpudpm://'" -- "$BIN/hyqctl" --hal "sim://mpudpm://239.255.76.67:7667" --no-rt
refused "'udpm://239.255.76.67'" "PORT" -- "$BIN/hyqctl" --hal "sim://udpm://239.255.76.67" --no-rt
refused "'127.0.0.1'" -- "$BIN/hyq-gait" --lcm "udpm://127.0.0.1:7667?ttl=0" stop
refused "'tll'" -- "$BIN/hyq-sim" --lcm "udpm://239.255.76.67:7667?tll=0" --quiet
refused "\$LCM_DEFAULT_URL" "'$tcpq'" -- env LCM_DEFAULT_URL="$tcpq" "$BIN/hyqctl" --hal sim:// --no-rt
refused "\$LCM_DEFAULT_URL" "'$tcpq'" -- env LCM_DEFAULT_URL="$tcpq" "$BIN/hyq-gait" stop

# $LCM_DEFAULT_URL is where hyq-gait publishes when --lcm is not given.
"$HELPERS/hyq-lcm-rx" --lcm "$url" --channel HYQ_GAIT_CMD --duration 10 >"$tmp/rx.log" 2>&1 &
rx=$!; pids+=("$rx")
wait_grep "$tmp/rx.log" "^listening" 10 || skip "LCM cannot open $url here: $(head -n 1 "$tmp/rx.log")"
LCM_DEFAULT_URL=$url "$BIN/hyq-gait" set --speed 0.1 >"$tmp/gait.log" 2>&1 || fail "hyq-gait on \$LCM_DEFAULT_URL failed"
wait_grep "$tmp/rx.log" "^recv HYQ_GAIT_CMD" 5 || fail "hyq-gait did not publish on \$LCM_DEFAULT_URL=$url"
stop TERM "$rx"
# a stop goes on HYQ_STOP (hyqctl reads it first, on a socket of its own)
"$HELPERS/hyq-lcm-rx" --lcm "$url" --channel HYQ_STOP --duration 10 >"$tmp/rx2.log" 2>&1 &
rx=$!; pids+=("$rx")
wait_grep "$tmp/rx2.log" "^listening" 10 || skip "LCM cannot open $url here: $(head -n 1 "$tmp/rx2.log")"
LCM_DEFAULT_URL=$url "$BIN/hyq-gait" stop >"$tmp/gait.log" 2>&1 || fail "hyq-gait stop on \$LCM_DEFAULT_URL failed"
wait_grep "$tmp/rx2.log" "^recv HYQ_STOP" 5 || fail "hyq-gait stop did not publish on HYQ_STOP at \$LCM_DEFAULT_URL=$url"
stop TERM "$rx"

# The library underneath: lcm_handle_timeout on a tcpq:// LCM without a server.
rc=0; timeout 10 "$HELPERS/hyq-lcm-rx" --lcm "$tcpq" --channel X --duration 1 >"$tmp/p.log" 2>&1 || rc=$?
[[ $rc == 1 ]] && grep -q "lcm_handle_timeout failed" "$tmp/p.log" ||
  fail "project liblcm on $tcpq: exit $rc, expected 1 (lcm_handle_timeout returns an error)"
if [[ -x $HELPERS/hyq-lcm-rx-debian ]]; then
  rc_d=0
  timeout 10 "$HELPERS/hyq-lcm-rx-debian" --lcm "$tcpq" --channel X --duration 1 >"$tmp/d.log" 2>&1 ||
    rc_d=$?
  why=""; (( rc_d == 134 )) && why=" (SIGABRT: $(grep -o 'bit out of range.*fd_set' "$tmp/d.log" | head -n 1))"
  echo "Debian liblcm 1.3.1 on $tcpq: exit $rc_d$why"
fi
ok "$n unsupported URLs refused with exit 2, the URL and its bad part named; \$LCM_DEFAULT_URL honoured;" \
  "the project's liblcm returns -1 from lcm_handle_timeout without a descriptor"
