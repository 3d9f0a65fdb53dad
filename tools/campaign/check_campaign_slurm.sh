#!/usr/bin/env bash
# The slurm engine against a real single-node Slurm (slurm-local.sh: munged, slurmctld, slurmd
# started here under a temporary folder, stopped at the end): the small campaign through
# sbatch --array gives the same results as the local engine; a campaign stopped with SIGTERM
# cancels its array; one killed (SIGKILL) while its array runs is followed to the end by the next
# run, with no trial twice; afterwards no daemon, job or trial is left. About 30 s.
. "$(dirname "$0")/../../tests/lib/check.sh"
. "$(dirname "$0")/campaign_lib.sh"
need_cmd "Debian: slurm-wlm munge" munged slurmctld slurmd sbatch squeue scancel
[[ $(id -u) == 0 ]] || skip "a throwaway slurmd needs root"
here=$(cd "$(dirname "$0")" && pwd)
small_spec "$TMP/spec.json"
"$CAMPAIGN" "$TMP/spec.json" --out "$TMP/local" --jobs 2 > /dev/null 2>&1 || fail "local reference run"

cat > "$TMP/inside.sh" <<'EOS'
set -u
source "$CHECK_LIB_FUNCS"
lines() { [[ -f $1/results.jsonl ]] && wc -l < "$1/results.jsonl" || echo 0; }
first_job() { "$PY" -c 'import json,sys; print(json.loads(open(sys.argv[1]).readline())["job"])' "$1/slurm/jobs.jsonl"; }
queued() { [[ -n $(squeue -h -j "$1" 2> /dev/null) ]]; }

echo "-- the small campaign through sbatch --array"
"$CAMPAIGN" "$TMP/spec.json" --out "$TMP/sl" --engine slurm > "$TMP/sl.txt" 2> "$TMP/sl.err" \
  || { cat "$TMP/sl.err"; fail "slurm engine exit $?"; }
[[ $(json_get "@$TMP/sl/slurm/jobs.jsonl" '(d["trials"], d["chunk"])') == "(8, 1)" ]] ||
  { cat "$TMP/sl.err"; fail "no array of 8 tasks of 1 trial (slurm/jobs.jsonl)"; }
(( $(ls "$TMP"/sl/slurm/run-*/*_[0-7].out | wc -l) == 8 )) || fail "not 8 array output files"
same_results "$TMP/local/results.jsonl" "$TMP/sl/results.jsonl" || fail "slurm and local differ"
grep 'wall time' "$TMP/sl.txt"

echo "-- an output folder with a '%' in its name (sbatch's filename patterns)"
"$CAMPAIGN" "$TMP/spec.json" --out "$TMP/pc%j%A" --engine slurm > /dev/null 2> "$TMP/pc.err" \
  || { cat "$TMP/pc.err"; fail "slurm engine with '%' in --out: exit $?"; }
same_results "$TMP/local/results.jsonl" "$TMP/pc%j%A/results.jsonl" || fail "slurm with '%' in --out differs"
echo "  --out $TMP/pc%j%A: the same results"

echo "-- SIGTERM: the array is cancelled"
setsid "$CAMPAIGN" "$TMP/spec.json" --out "$TMP/term" --engine slurm --jobs 1 > /dev/null 2> "$TMP/term.err" &
pid=$!
for _ in $(seq 200); do (( $(lines "$TMP/term") >= 1 )) && break; sleep 0.1; done
(( $(lines "$TMP/term") >= 1 )) || { cat "$TMP/term.err"; fail "no result in 20 s"; }
kill -TERM "$pid"; { wait "$pid"; } 2> /dev/null; st=$?
[[ $st == 130 ]] || fail "SIGTERM: exit $st"
job=$(first_job "$TMP/term")
for _ in $(seq 50); do queued "$job" || break; sleep 0.2; done
queued "$job" && fail "job $job still queued after SIGTERM"
echo "  job $job cancelled after $(lines "$TMP/term") results"

echo "-- SIGKILL while the array runs; the next run follows it"
setsid "$CAMPAIGN" "$TMP/spec.json" --out "$TMP/kill" --engine slurm --jobs 1 > /dev/null 2> "$TMP/kill.err" &
pid=$!
for _ in $(seq 200); do (( $(lines "$TMP/kill") >= 1 )) && break; sleep 0.1; done
kill -KILL -- "-$pid"; { wait "$pid"; } 2> /dev/null
job=$(first_job "$TMP/kill")
queued "$job" || fail "job $job finished before the kill: the check proves nothing (make it longer)"
"$CAMPAIGN" "$TMP/spec.json" --out "$TMP/kill" --engine slurm > /dev/null 2> "$TMP/kill2.err" \
  || { cat "$TMP/kill2.err"; fail "the run after SIGKILL exit $?"; }
[[ $(json_get "$(tr -d '\n' < "$TMP/kill/summary.json")" 'd["run"]["followed_jobs"]') == "[\"$job\"]" ]] ||
  { cat "$TMP/kill2.err"; fail "did not follow job $job"; }
same_results "$TMP/local/results.jsonl" "$TMP/kill/results.jsonl" || fail "after SIGKILL + rerun"
none_left "the slurm campaigns"
EOS
{
  declare -f fail check_show_logs json_get same_results own_trials none_left
  declare -p check_json_py
  echo "PY=$PY CHECK_PY=$CHECK_PY TMP=$TMP tmp=$tmp CAMPAIGN=$CAMPAIGN"
} > "$TMP/funcs.sh"
CHECK_LIB_FUNCS=$TMP/funcs.sh "$here/slurm-local.sh" "$TMP/slurm" --cpus 2 -- bash "$TMP/inside.sh"
st=$?
[[ $st == 0 ]] || { tail -n 5 "$TMP"/slurm/log/*.log; fail "inside the cluster (exit $st)"; }
# slurm-local stopped everything: none of its daemons or job steps, nothing of ours running.
for f in slurmctld.pid slurmd.pid munge/munged.pid; do
  p=$(cat "$TMP/slurm/$f" 2> /dev/null) && kill -0 "$p" 2> /dev/null && fail "$f: pid $p still running"
done
left=$(find /proc/[0-9]*/fd -lname "$TMP/slurm/*" 2> /dev/null | cut -d/ -f3 | sort -u)
[[ -z $left ]] || fail "processes with files of the test cluster open: $left"
none_left "the cluster's stop"
echo "slurm: ok"
