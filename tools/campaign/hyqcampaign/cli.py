"""hyq-campaign's command line: spec, store, engine, summary. See tools/campaign/README.md.

Exit status: 0 every trial has a result; 1 some trials ended in an error (hyq-trial failed) or did
not run; 2 bad usage or spec (nothing run); 130 interrupted (what finished is kept)."""

import argparse
import json
import os
import signal
import sys
import time

from . import engines, options, plot, report
from .spec import Spec, SpecError, key_of, trial_argv
from .store import Store, StoreError

PROG = "hyq-campaign"


def die(msg, code=2):
    print(f"{PROG}: {msg}", file=sys.stderr)
    sys.exit(code)


def parse_args(argv):
    ap = argparse.ArgumentParser(prog=PROG, description="Run a campaign of hyq-trial runs from a JSON spec.")
    ap.add_argument("--version", action="version",
                    version=f"{PROG} " + os.environ.get("HYQ_CAMPAIGN_VERSION", "unknown"),
                    help="the version (git describe at build time), exit 0")
    ap.add_argument("spec", metavar="SPEC.json")
    ap.add_argument("--out", required=True, metavar="DIR", help="results.jsonl, summary.json, map.png")
    ap.add_argument("--engine", choices=sorted(engines.ENGINES), default="local")
    ap.add_argument("--jobs", type=int, metavar="N",
                    help="trials at once (local, parallel: default nproc; slurm: array throttle, default none)")
    ap.add_argument("--by", metavar="OPT[:BINS],...", help="the table's cells (default: the spec's by, "
                    "else its grid options); OPT:BINS cuts a random range into BINS equal bins")
    ap.add_argument("--compare", metavar="OPT", help="a grid option shown side by side")
    ap.add_argument("--hyq-trial", metavar="PATH", default=os.environ.get("HYQ_TRIAL"),
                    help="the hyq-trial program (default: $HYQ_TRIAL, set by the build's launcher)")
    ap.add_argument("--timeout", type=float, metavar="S", help="wall time limit per trial (an error past it)")
    ap.add_argument("--retry-errors", action="store_true", help="run again the trials that ended in an error")
    ap.add_argument("--report-only", action="store_true", help="run nothing; summary, table and map from DIR")
    ap.add_argument("--dry-run", action="store_true", help="check the spec, print the trial count and the first "
                    "trial's command line; run nothing")
    ap.add_argument("--sshloginfile", metavar="FILE", help="parallel: run on the machines listed in FILE")
    ap.add_argument("--parallel-opt", action="append", default=[], metavar="ARG",
                    help="parallel: pass ARG to GNU parallel (repeatable)")
    ap.add_argument("--sbatch-opt", action="append", default=[], metavar="ARG",
                    help="slurm: pass ARG to sbatch, e.g. --sbatch-opt=--partition=cpu (repeatable)")
    ap.add_argument("--chunk", type=int, metavar="K", help="trials per parallel job (default 1) or per slurm "
                    "array task (default: ceil(trials / 100))")
    ap.add_argument("--limit", type=int, metavar="N", help="run at most N of the trials still to do (the first "
                    "in spec order, seeds outermost); a later run without it does the rest")
    ap.add_argument("--quiet", action="store_true", help="no progress lines")
    a = ap.parse_args(argv)
    for name in ("jobs", "chunk", "limit"):
        v = getattr(a, name)
        if v is not None and v < 1:
            ap.error(f"--{name}: a positive integer, not {v}")
    if a.timeout is not None and not a.timeout > 0:
        ap.error("--timeout: a positive number of seconds")
    for opt, val, engs in (("--sshloginfile", a.sshloginfile, ("parallel",)),
                           ("--parallel-opt", a.parallel_opt, ("parallel",)),
                           ("--sbatch-opt", a.sbatch_opt, ("slurm",)),
                           ("--chunk", a.chunk, ("parallel", "slurm"))):
        if val and a.engine not in engs:
            ap.error(f"{opt} is for --engine {' or '.join(engs)}, not {a.engine}")
    if a.sshloginfile and not os.path.isfile(a.sshloginfile):
        ap.error(f"--sshloginfile {a.sshloginfile}: no such file")
    return a


class Progress:
    """done/total, rate and ETA on stderr: one line rewritten on a terminal, else a line every 10 s."""

    def __init__(self, total, done, quiet):
        self.total, self.done, self.quiet = total, done, quiet
        self.ran = 0
        self.counts = {"ok": 0, "fail": 0, "err": 0}
        self.t0 = time.monotonic()
        self.last = 0.0
        self.shown = None
        self.tty = sys.stderr.isatty()

    def add(self, rec):
        self.ran += 1
        self.done += 1
        if "error" in rec:
            self.counts["err"] += 1
        elif rec["result"].get("success") is True:
            self.counts["ok"] += 1
        else:
            self.counts["fail"] += 1
        self.show()

    def show(self, final=False):
        if self.quiet:
            return
        now = time.monotonic()
        if not self.tty and (self.shown == self.done if final else
                             now - self.last < 10.0 and self.done < self.total):
            return
        self.last, self.shown = now, self.done
        dt = now - self.t0
        rate = self.ran / dt if dt > 0 else 0.0
        left = self.total - self.done
        eta = _hms(left / rate) if rate > 0 and left else "-"
        c = self.counts
        line = (f"[{self.done}/{self.total}] {100 * self.done / max(1, self.total):.0f}%  "
                f"{rate:.2f} trials/s  ETA {eta}  (this run: ok {c['ok']}, failed {c['fail']}, errors {c['err']})")
        if self.tty:
            sys.stderr.write("\r\033[K" + line + ("\n" if final else ""))
        else:
            sys.stderr.write(line + "\n")
        sys.stderr.flush()


def _hms(s):
    s = int(round(s))
    return f"{s // 3600}h{s // 60 % 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


def find_trial(a):
    path = a.hyq_trial
    if not path:
        die("no hyq-trial: give --hyq-trial PATH or set HYQ_TRIAL (build/bin/hyq-campaign sets it)")
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        die(f"--hyq-trial {path}: not an executable file")
    return os.path.abspath(path)


def load_spec(a, opts):
    try:
        with open(a.spec) as f:
            raw = json.load(f)
    except OSError as e:
        die(f"{a.spec}: {e.strerror}")
    except json.JSONDecodeError as e:
        die(f"{a.spec}: not valid JSON: {e}")
    try:
        spec = Spec(raw, opts, a.spec)
        if a.compare is not None:
            if a.compare not in spec.grid:
                raise SpecError(f"--compare: names a grid option, not '{a.compare}'")
            spec.compare = a.compare
        by = spec.parse_by(a.by, "--by") if a.by is not None else spec.default_by()
        by = [(n, b) for n, b in by if n != spec.compare]
    except SpecError as e:
        die(f"{a.spec}: {e}")
    return raw, spec, by


def main(argv):
    a = parse_args(argv)
    t_start = time.monotonic()
    started = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    trial_bin = find_trial(a)
    try:
        opts = options.discover(trial_bin)
    except options.OptionsError as e:
        die(str(e))
    raw, spec, by = load_spec(a, opts)
    try:
        spec.check_with_program(trial_bin)
    except SpecError as e:
        die(f"{a.spec}: {e}")
    trials, dropped = spec.trials()
    if dropped:
        print(f"{PROG}: {dropped} random samples repeat others (int ranges) and were dropped", file=sys.stderr)
    if a.dry_run:
        print(f"{len(trials)} trials")
        print(" ".join([trial_bin] + trial_argv(trials[0], opts)))
        return 0

    if a.report_only and not os.path.exists(os.path.join(a.out, "results.jsonl")):
        die(f"--report-only: no {os.path.join(a.out, 'results.jsonl')}")
    jobs_given = a.jobs is not None
    jobs = a.jobs or os.cpu_count() or 1
    eng = None
    if not a.report_only:
        popts = list(a.parallel_opt) + (["--sshloginfile", a.sshloginfile] if a.sshloginfile else [])
        try:
            eng = engines.ENGINES[a.engine](jobs=jobs, timeout_s=a.timeout, parallel_opts=popts,
                                            sbatch_opts=a.sbatch_opt, chunk=a.chunk, jobs_given=jobs_given)
        except engines.EngineError as e:
            die(str(e))

    os.makedirs(a.out, exist_ok=True)
    work = os.path.join(a.out, "work")
    os.makedirs(work, exist_ok=True)
    with open(os.path.join(a.out, "spec.json"), "w") as f:
        json.dump(raw, f, indent=2)
        f.write("\n")
    try:
        store = Store(os.path.join(a.out, "results.jsonl"))
    except StoreError as e:
        die(str(e))

    planned = {key_of(p): p for p in trials}
    progress = Progress(len(trials), 0, a.quiet)

    def record(rec):
        if store.add(rec) and key_of(rec["params"]) in planned:
            progress.add(rec)

    interrupted = False
    followed, done_before, to_run = [], 0, 0
    signal.signal(signal.SIGTERM, _on_term)
    try:
        # Records that an earlier run's slurm array wrote after that run stopped following it.
        followed = engines.harvest_earlier(a.out, lambda r: store.add(r),
                                           attach=a.engine == "slurm" and not a.report_only)
        if a.retry_errors:
            store.drop([k for k in planned if store.has(k) and "error" in store.records[k]])
        pending = [p for k, p in planned.items() if not store.has(k)]
        progress.done = len(trials) - len(pending)
        progress.t0 = time.monotonic()
        limited = ""
        if a.limit is not None and a.limit < len(pending):
            limited = f", {a.limit} of them now (--limit)"
            pending = pending[:a.limit]
            progress.total = progress.done + len(pending)
        done_before, to_run = progress.done, len(pending)
        # What this run found and set out to do, before it runs anything (a killed run leaves it)
        with open(os.path.join(a.out, "run.json"), "w") as f:
            json.dump({"started": started, "engine": a.engine, "planned": len(trials),
                       "done_before": done_before, "to_run": to_run}, f)
            f.write("\n")
        print(f"{PROG}: {len(trials)} trials, {progress.done} done, {len(trials) - progress.done} to run{limited}"
              + ("" if a.report_only or not pending else f" ({a.engine}, jobs {jobs if jobs_given or a.engine != 'slurm' else 'unthrottled'})"),
              file=sys.stderr)
        if pending and eng is not None:
            tasks = [(p, trial_argv(p, opts)) for p in pending]
            eng.run(trial_bin, tasks, record, os.path.abspath(work))
            progress.show(final=True)
    except engines.EngineError as e:
        die(str(e), 1)
    except KeyboardInterrupt:
        interrupted = True
        progress.show(final=True)
        print(f"{PROG}: interrupted; the finished trials are kept, rerun the same command to go on",
              file=sys.stderr)
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
    store.close()
    wall_s = time.monotonic() - t_start

    rows = [store.records[k] for k in planned if store.has(k)]
    summary = report.summarize(spec, rows, len(trials), by, spec.compare)
    summary["others_in_dir"] = len(store.records) - len(rows)
    run = {"started": started, "engine": a.engine, "jobs": jobs if (jobs_given or a.engine != "slurm") else None,
           "ran": progress.ran, "wall_s": round(wall_s, 3),
           "trials_per_s": round(progress.ran / wall_s, 4) if wall_s > 0 else None,
           "interrupted": interrupted, "hyq_trial": trial_bin,
           "planned": len(trials), "done_before": done_before, "to_run": to_run,
           "followed_jobs": followed}
    # Every run that ran trials, so a --report-only (or a resumed run) keeps the earlier timings.
    try:
        with open(os.path.join(a.out, "summary.json")) as f:
            runs = json.load(f).get("runs", [])
    except (OSError, ValueError, AttributeError):
        runs = []
    if progress.ran:
        runs.append(run)
    summary["run"], summary["runs"] = run, runs
    tmp = os.path.join(a.out, "summary.json.tmp")
    with open(tmp, "w") as f:
        json.dump(summary, f, indent=1)
        f.write("\n")
    os.replace(tmp, os.path.join(a.out, "summary.json"))
    print(report.table(summary))
    why_not = plot.can_map(summary)
    map_path = os.path.join(a.out, "map.png")
    if why_not is None:
        try:
            plot.draw(summary, map_path)
            print(f"map: {map_path}")
        except ImportError as e:
            print(f"{PROG}: no map.png: {e} (Debian: python3-matplotlib)", file=sys.stderr)
    else:
        if os.path.exists(map_path):
            os.unlink(map_path)  # an older run's map would not match this summary
        if spec.grid or spec.ranges:
            print(f"no map.png: {why_not}")
    rate = f", {progress.ran / wall_s:.3f} trials/s" if progress.ran and wall_s > 0 else ""
    print(f"wall time {wall_s:.1f} s, {progress.ran} trials run{rate}")
    if summary["others_in_dir"]:
        print(f"({summary['others_in_dir']} results in {a.out} are not trials of this spec: not counted)")
    if interrupted:
        return 130
    return 0 if summary["missing"] == 0 and summary["error"] == 0 else 1


def _on_term(_signum, _frame):
    raise KeyboardInterrupt  # SIGTERM stops like Ctrl-C: running trials killed, finished ones kept
