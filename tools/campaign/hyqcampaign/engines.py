"""Where trials run: local (a pool of worker threads, each running one hyq-trial process at a
time), parallel (GNU parallel, which --sshloginfile takes to other machines), slurm (a job
array, one task per chunk of trials). Every engine hands the campaign one record per finished
trial; a trial that the campaign itself stopped (Ctrl-C, SIGTERM) is not recorded, so the next
run does it again.

The parallel and slurm engines run this program in worker mode (`--worker TASKS.json`), which
runs trials from a task file and prints one record per line; on other machines that needs the
same paths (a shared file system, as on a cluster)."""

import glob
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed

from .worker import run_trial, write_tasks


class EngineError(Exception):
    pass


def _worker_cmd(task_file):
    # -S: the worker needs only the standard library, and skipping site saves ~30 ms a trial.
    return [sys.executable, "-S", os.path.abspath(sys.argv[0]), "--worker", task_file]


# ---- local ----------------------------------------------------------------------------------
class LocalEngine:
    name = "local"

    def __init__(self, jobs, timeout_s=None, **_):
        self.jobs = jobs
        self.timeout_s = timeout_s

    def run(self, trial_bin, tasks, record, workdir):
        procs = set()
        lock = threading.Lock()
        stop = threading.Event()

        def one(t):
            if stop.is_set():
                return None
            mine = []

            def started(p):
                mine.append(p)
                with lock:
                    procs.add(p)
                if stop.is_set():
                    p.kill()

            rec = run_trial(trial_bin, t[1], t[0], self.timeout_s, started)
            with lock:
                procs.difference_update(mine)
            return None if stop.is_set() else rec

        ex = ThreadPoolExecutor(max_workers=self.jobs)
        futs = [ex.submit(one, t) for t in tasks]
        try:
            for f in as_completed(futs):
                rec = f.result()
                if rec is not None:
                    record(rec)
        except BaseException:
            stop.set()
            for f in futs:
                f.cancel()
            with lock:
                for p in procs:
                    if p.poll() is None:
                        p.kill()
            raise
        finally:
            ex.shutdown(wait=True)


# ---- GNU parallel ---------------------------------------------------------------------------
class ParallelEngine:
    name = "parallel"

    def __init__(self, jobs, timeout_s=None, parallel_opts=(), chunk=None, **_):
        if not shutil.which("parallel"):
            raise EngineError("--engine parallel: GNU parallel is not installed (Debian: parallel)")
        self.jobs = jobs
        self.timeout_s = timeout_s
        self.opts = list(parallel_opts)
        self.chunk = chunk or 1

    def run(self, trial_bin, tasks, record, workdir):
        task_file = os.path.join(workdir, f"tasks-parallel-{os.getpid()}.json")
        idx_file = task_file[:-5] + ".idx"
        write_tasks(task_file, trial_bin, tasks, self.timeout_s)
        with open(idx_file, "w") as f:
            f.writelines(f"{i}\n" for i in range(-(-len(tasks) // self.chunk)))
        # One job per chunk of trials (the per-job cost, a Python start and, on other machines,
        # an ssh connection, is paid once a chunk); --line-buffer passes each record on as soon
        # as the worker prints it.
        cmd = (["parallel", "--will-cite", "--line-buffer", "--jobs", str(self.jobs), "--joblog",
                os.path.join(workdir, "parallel.joblog"), "--arg-file", idx_file, "-q"]
               + self.opts + _worker_cmd(task_file) + ["--chunk", "{}", "--chunk-size", str(self.chunk)])
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True,
                                start_new_session=True)
        try:
            for line in proc.stdout:
                line = line.strip()
                if not line:
                    continue
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:
                    print(f"hyq-campaign: parallel printed a line that is no record: {line[:200]}",
                          file=sys.stderr)
                    continue
                if isinstance(rec, dict) and "params" in rec:
                    record(rec)
            rc = proc.wait()
        except BaseException:
            _stop_parallel(proc)
            raise
        if rc != 0:
            print(f"hyq-campaign: parallel exited {rc} (see {workdir}/parallel.joblog)", file=sys.stderr)
        for p in (task_file, idx_file):
            os.unlink(p)


def _stop_parallel(proc):
    """GNU parallel stops starting jobs at the first SIGTERM and kills the running ones (its
    --termseq: TERM, then KILL) at the second; the workers kill their trial on TERM."""
    for _ in range(2):
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            time.sleep(0.2)
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


# ---- Slurm ----------------------------------------------------------------------------------
class SlurmEngine:
    """One array task per chunk of trials (sbatch --array). Each task runs its trials one after
    another in worker mode; its stdout (the array's output file %A_%a.out) gets a record per
    finished trial, which this side reads as they come while polling squeue until the array has
    left the queue. Throttle: --jobs N gives --array=0-M%N."""
    name = "slurm"
    POLL_S = 1.0

    def __init__(self, jobs, timeout_s=None, chunk=None, sbatch_opts=(), jobs_given=False, **_):
        for prog in ("sbatch", "squeue", "scancel"):
            if not shutil.which(prog):
                raise EngineError(f"--engine slurm: {prog} is not installed (Debian: slurm-client)")
        self.jobs = jobs if jobs_given else None
        self.timeout_s = timeout_s
        self.chunk = chunk
        self.opts = list(sbatch_opts)

    @staticmethod
    def jobs_file(outdir):
        return os.path.join(outdir, "slurm", "jobs.jsonl")

    def run(self, trial_bin, tasks, record, workdir):
        outdir = os.path.dirname(workdir)
        chunk = self.chunk or max(1, -(-len(tasks) // 100))
        n_chunks = -(-len(tasks) // chunk)
        run_dir = os.path.join(outdir, "slurm", time.strftime("run-%Y%m%d-%H%M%S-") + str(os.getpid()))
        os.makedirs(run_dir)
        task_file = os.path.join(run_dir, "tasks.json")
        write_tasks(task_file, trial_bin, tasks, self.timeout_s)
        script = os.path.join(run_dir, "task.sh")
        worker = " ".join(_shq(a) for a in _worker_cmd(task_file))
        with open(script, "w") as f:
            f.write("#!/bin/sh\n# One array task: trials [i*K, (i+1)*K) of tasks.json, K = chunk.\n"
                    f"exec {worker} --chunk \"$SLURM_ARRAY_TASK_ID\" --chunk-size {chunk}\n")
        os.chmod(script, 0o755)
        array = f"0-{n_chunks - 1}" + (f"%{self.jobs}" if self.jobs else "")
        # sbatch expands %j, %A, ... in the output paths: a '%' of --out is written %% there
        # (unescaped, the outputs went elsewhere: "0 run, 2 not run", no reason given)
        pat = run_dir.replace("%", "%%")
        cmd = (["sbatch", "--parsable", f"--array={array}", "--job-name=hyq-campaign",
                f"--output={pat}/%A_%a.out", f"--error={pat}/%A_%a.err", "--ntasks=1",
                "--cpus-per-task=1", f"--chdir={run_dir}"] + self.opts + [script])
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise EngineError(f"sbatch failed ({r.returncode}): {r.stderr.strip()}")
        job = r.stdout.strip().split(";")[0]
        with open(self.jobs_file(outdir), "a") as f:
            f.write(json.dumps({"job": job, "dir": run_dir, "trials": len(tasks), "chunk": chunk}) + "\n")
        print(f"hyq-campaign: slurm job {job}: {n_chunks} array tasks of {chunk} trials "
              f"(output in {run_dir})", file=sys.stderr)
        try:
            wait_job(job, run_dir, record, self.POLL_S)
        except BaseException:
            subprocess.run(["scancel", job], capture_output=True)
            raise
        bad = []
        for p in glob.glob(os.path.join(run_dir, "*.err")):
            if os.path.getsize(p) > 0:
                bad.append(p)
            else:
                os.unlink(p)
        if bad:
            print(f"hyq-campaign: {len(bad)} array task(s) wrote to stderr, e.g. {bad[0]}", file=sys.stderr)


def _shq(s):
    return "'" + s.replace("'", "'\\''") + "'"


def job_active(job):
    """True while the job (any task of the array) is in the queue; None if squeue failed."""
    r = subprocess.run(["squeue", "-h", "-j", job, "-o", "%T"], capture_output=True, text=True)
    if r.returncode != 0:
        if "Invalid job id" in r.stderr:
            return False
        return None
    return bool(r.stdout.strip())


class Harvester:
    """Reads the records the array tasks wrote so far (complete lines only)."""

    def __init__(self, run_dir):
        self.run_dir = run_dir
        self.offsets = {}

    def collect(self, record):
        for path in sorted(glob.glob(os.path.join(self.run_dir, "*.out"))):
            off = self.offsets.get(path, 0)
            with open(path, "rb") as f:
                f.seek(off)
                data = f.read()
            end = data.rfind(b"\n") + 1
            for line in data[:end].splitlines():
                try:
                    rec = json.loads(line)
                except ValueError:
                    continue
                if isinstance(rec, dict) and "params" in rec:
                    record(rec)
            self.offsets[path] = off + end


def wait_job(job, run_dir, record, poll_s):
    h = Harvester(run_dir)
    failures = 0
    while True:
        h.collect(record)
        active = job_active(job)
        if active is False:
            break
        if active is None:
            failures += 1
            if failures > 60:
                raise EngineError(f"squeue keeps failing for job {job}; its results stay in {run_dir}")
        else:
            failures = 0
        time.sleep(poll_s)
    h.collect(record)


def harvest_earlier(outdir, record, attach):
    """Records of slurm runs of this campaign that an earlier hyq-campaign did not collect (it
    was killed while the array ran). attach: wait for a job still in the queue; else refuse.
    Returns the ids of the jobs it followed (waited for)."""
    path = SlurmEngine.jobs_file(outdir)
    followed = []
    if not os.path.exists(path):
        return followed
    with open(path) as f:
        jobs = [json.loads(l) for l in f if l.strip()]
    for j in jobs:
        if os.path.isdir(j["dir"]):
            active = job_active(j["job"]) if shutil.which("squeue") else False
            if active:
                if not attach:
                    raise EngineError(f"slurm job {j['job']} of this campaign is still queued or running; "
                                      "wait for it, scancel it, or rerun with --engine slurm to follow it")
                print(f"hyq-campaign: following slurm job {j['job']} of an earlier run", file=sys.stderr)
                wait_job(j["job"], j["dir"], record, SlurmEngine.POLL_S)
                followed.append(j["job"])
            else:
                Harvester(j["dir"]).collect(record)
    return followed


ENGINES = {"local": LocalEngine, "parallel": ParallelEngine, "slurm": SlurmEngine}
