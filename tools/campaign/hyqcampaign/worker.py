"""Worker mode and one trial: `hyq_campaign.py --worker TASKS.json (--index I | --chunk C
--chunk-size K)` runs trials of a task file and prints one record per stdout line (the parallel
and slurm engines run it; the local engine calls run_trial directly). Standard library only, and
little of it: it starts once per trial under GNU parallel."""

import json
import os
import signal
import subprocess
import sys

STDERR_KEEP = 2000


# ---- one trial ------------------------------------------------------------------------------
def run_trial(trial_bin, argv, params, timeout_s=None, started=None):
    """Run hyq-trial; its record. started(proc) lets a caller keep the process to stop it."""
    try:
        proc = subprocess.Popen([trial_bin] + argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                stdin=subprocess.DEVNULL, text=True)
    except OSError as e:
        return {"params": params, "error": {"exit": None, "message": f"cannot run {trial_bin}: {e.strerror}"}}
    if started:
        started(proc)
    try:
        out, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        return {"params": params, "error": {"exit": None, "timed_out": True,
                                            "message": f"timed out after {timeout_s} s",
                                            "stderr": err[-STDERR_KEEP:]}}
    rc = proc.returncode
    lines = [l for l in out.splitlines() if l.strip()]
    result = None
    if lines:
        try:
            result = json.loads(lines[-1])
        except json.JSONDecodeError:
            result = None
        if not isinstance(result, dict):
            result = None
    if rc == 0 and result is not None:
        return {"params": params, "result": result}
    if rc < 0:
        msg = f"killed by signal {-rc}"
    elif rc != 0:
        msg = (err.strip().splitlines() or [f"exit {rc}"])[-1]
    else:
        msg = "no JSON on the last stdout line"
    e = {"exit": rc, "message": msg, "stderr": err[-STDERR_KEEP:]}
    if result is not None:
        e["result"] = result
    return {"params": params, "error": e}


def write_tasks(path, trial_bin, tasks, timeout_s):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump({"trial_bin": trial_bin, "timeout_s": timeout_s,
                   "tasks": [{"params": p, "argv": a} for p, a in tasks]}, f)
    os.replace(tmp, path)


def worker_main(task_file, indices):
    """Worker mode: run the trials at indices of task_file, one record per stdout line. SIGTERM
    (scancel, parallel's kill) stops the running trial and exits without a record for it."""
    with open(task_file) as f:
        doc = json.load(f)
    current = []

    def on_term(signum, _frame):
        for p in current:
            if p.poll() is None:
                p.kill()
        os._exit(128 + signum)

    signal.signal(signal.SIGTERM, on_term)
    signal.signal(signal.SIGINT, on_term)
    tasks = doc["tasks"]
    for i in indices:
        if not 0 <= i < len(tasks):
            continue
        t = tasks[i]
        rec = run_trial(doc["trial_bin"], t["argv"], t["params"], doc.get("timeout_s"),
                        started=lambda p: current.__setitem__(slice(None), [p]))
        sys.stdout.write(json.dumps(rec, separators=(", ", ": ")) + "\n")
        sys.stdout.flush()
    return 0



def main(argv):
    """argv: TASKS.json --index I | TASKS.json --chunk C --chunk-size K"""
    usage = "usage: hyq_campaign.py --worker TASKS.json (--index I | --chunk C --chunk-size K)"
    try:
        task_file, rest = argv[0], argv[1:]
        kv = dict(zip(rest[::2], (int(v) for v in rest[1::2])))
        if len(rest) % 2 or not set(kv) <= {"--index", "--chunk", "--chunk-size"}:
            raise ValueError
        if "--index" in kv:
            idx = [kv["--index"]]
        else:
            k = kv.get("--chunk-size", 1)
            idx = range(kv["--chunk"] * k, (kv["--chunk"] + 1) * k)
    except (IndexError, KeyError, ValueError):
        print(usage, file=sys.stderr)
        return 2
    return worker_main(task_file, idx)
