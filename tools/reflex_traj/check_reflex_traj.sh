#!/usr/bin/env bash
# reflex-traj: header, first row (r = 0, theta = theta0), peak of r = r_max within 0.1 % for a
# few settings, the peak after the pulse, one row per dt, theta falling, x^2 + z^2 = r^2; exit
# status 2 on bad input.
. "$(dirname "$0")/../../tests/lib/check.sh"
need reflex-traj
tool=$BIN/reflex-traj
run() { $RUN "$tool" "$@"; }
err() { bad "$*"; }

for set in "0.5 0.1 150 0.05 0.001" "0.1 0.13 135 0.02 0.001" "1.0 0.05 120 0.2 0.0007"; do
  read -r trfx rmax th tret dt <<<"$set"
  out=$(run --t-rfx "$trfx" --r-max "$rmax" --theta0 "$th" --t-ret "$tret" --dt "$dt") ||
    { err "exit $? for $set"; continue; }
  [[ $(head -1 <<<"$out") == "t,r,theta_deg,x,z" ]] || err "header for $set"
  awk -F, -v rmax="$rmax" -v th="$th" -v tret="$tret" -v trfx="$trfx" -v dt="$dt" '
    NR == 2 { if ($1 != 0 || $2 != 0 || $3 != th) { print "first row " $0; bad = 1 } }
    NR > 1 { n++; if ($2 > m) { m = $2; tm = $1 }
             if (NR > 2 && ($1 - prev) - dt > 1e-9 * dt + 1e-12) { print "gap at " $1; bad = 1 }
             if (NR > 2 && $3 > pth + 1e-9) { print "theta rises at " $1; bad = 1 }
             e = $4 * $4 + $5 * $5 - $2 * $2; if (e < 0) e = -e
             if (e > 1e-7 * rmax * rmax) { print "x^2 + z^2 != r^2 at " $1; bad = 1 }
             prev = $1; pth = $3 }
    END {
      rel = (m - rmax) / rmax; if (rel < 0) rel = -rel
      if (rel > 1e-3) { print "peak " m " vs " rmax; bad = 1 }
      if (tm <= tret) { print "peak at " tm " before the pulse end " tret; bad = 1 }
      want = int(3 * trfx / dt + 1e-9) + 1
      if (n != want) { print "rows " n " want " want; bad = 1 }
      printf "  t_rfx %s r_max %s: peak %.6g (%.2e rel) at %.4f s, %d rows\n", trfx, rmax, m, rel, tm, n
      exit bad }' <<<"$out" || err "checks for $set"
done

good=(--t-rfx 0.5 --r-max 0.1 --theta0 150 --t-ret 0.05 --dt 0.001)
expect2() {
  local want=$1; shift
  msg=$(run "$@" 2>&1 >/dev/null); rc=$?
  [[ $rc == 2 ]] || err "exit $rc (want 2) for: $*"
  [[ $msg == *"$want"* ]] || err "message '$msg' does not name $want for: $*"
}
expect2 --dt "${good[@]}" --dt 0
expect2 --dt "${good[@]}" --dt -0.001
expect2 --t-rfx "${good[@]}" --t-rfx 0
expect2 --t-rfx "${good[@]}" --t-rfx nan
expect2 --r-max "${good[@]}" --r-max -0.1
expect2 --r-max "${good[@]}" --r-max inf
expect2 --theta0 "${good[@]}" --theta0 -10
expect2 --theta0 "${good[@]}" --theta0 200
expect2 --t-ret "${good[@]}" --t-ret abc
expect2 --duration "${good[@]}" --duration 0
expect2 --bogus "${good[@]}" --bogus 1
expect2 --t-ret --t-rfx 0.5 --r-max 0.1 --theta0 150 --dt 0.001
expect2 --dt --t-rfx 0.5 --r-max 0.1 --theta0 150 --t-ret 0.05 --dt
check_done
