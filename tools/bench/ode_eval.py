#!/usr/bin/env python3
"""ODE settings against speed and the fidelity checks (make ode-eval; docs/performance.md).

For every setting (HYQ_ODE_OPTS of tools/bench/ode_opts.c):
  - total mass and the standing vertical force sum (bench_sim --stand: PD stand, last 0.5 s of 3 s)
    against m g (within 1 %);
  - physics-only speed: bench_sim --once 0.11 (10 s of open-loop stepping), CPU time per step,
    median of RUNS runs interleaved over the settings; its max foot penetration;
  - closed-loop trials, seeds 1..SEEDS, the paper's two settings (hyq-trial defaults: 11 cm
    platform, Hs 9 cm; and --obstacle-height 0.08 --step-height 0.07): step-up success with its
    95 % Wilson interval, max foot penetration (median and max over the trials), max hinge error
    (anchor separation, axis angle), trial real-time factor (CPU);
  - determinism: seed 1 (11 cm) twice gives the same JSON (wall time aside).
Environment: SEEDS (40), RUNS (3), JOBS (2), ODE_EVAL_SETTINGS (names separated by ";"; all;
the first listed is the reference of the speed-up and "same JSON" columns: keep "default" in).
Takes about 30 min for all settings on a busy 2-core machine.
Writes $O/ode-eval/results.json and table.md and prints the table.
"""
import concurrent.futures as cf
import json
import math
import os
import re
import statistics
import subprocess
import sys
import time

O = os.environ.get("O", "build")
BIN = os.environ.get("BIN", os.path.join(O, "bench"))  # the *-odeopts builds
SEEDS = int(os.environ.get("SEEDS", "40"))
RUNS = int(os.environ.get("RUNS", "3"))
JOBS = int(os.environ.get("JOBS", "2"))

SETTINGS = [
    ("default", ""),
    ("hash space", "space=hash"),
    ("quadtree space", "space=quadtree"),
    ("1 contact/pair", "contacts=1"),
    ("2 contacts/pair", "contacts=2"),
    ("QuickStep 5 it, SOR 1.3", "solver=quick,iters=5"),
    ("QuickStep 10 it, SOR 1.3", "solver=quick,iters=10"),
    ("QuickStep 20 it, SOR 1.3", "solver=quick,iters=20"),
    ("QuickStep 50 it, SOR 1.3", "solver=quick,iters=50"),
    ("QuickStep 100 it, SOR 1.3", "solver=quick,iters=100"),
    ("QuickStep 50 it, SOR 1.0", "solver=quick,iters=50,sor=1.0"),
]
PAPER = [("11/9", []), ("8/7", ["--obstacle-height", "0.08", "--step-height", "0.07"])]


def wilson(k, n, z=1.96):
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (c - h, c + h)


def run(cmd, opts):
    env = dict(os.environ, HYQ_ODE_OPTS=opts)
    t0 = time.monotonic()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    wall = time.monotonic() - t0
    if p.returncode not in (0, 1):
        raise RuntimeError("%s (HYQ_ODE_OPTS=%s) exit %d: %s" % (" ".join(cmd), opts,
                                                                  p.returncode, p.stderr[-500:]))
    out = json.loads(p.stdout.strip().splitlines()[-1])
    ev = [json.loads(l)["ode_eval"] for l in p.stderr.splitlines() if l.startswith('{"ode_eval"')]
    return out, (ev[-1] if ev else None), p.stdout.strip().splitlines()[-1], wall


def trial(opts, extra, seed):
    out, ev, line, wall = run([os.path.join(BIN, "hyq-trial-odeopts"), "--quiet", "--seed",
                               str(seed)] + extra, opts)
    return out, ev, line


def main():
    names = os.environ.get("ODE_EVAL_SETTINGS")
    settings = [s for s in SETTINGS if not names or s[0] in names.split(";")]
    outdir = os.path.join(O, "ode-eval")
    os.makedirs(outdir, exist_ok=True)
    bsim = os.path.join(BIN, "bench_sim-odeopts")
    t_start = time.monotonic()
    res = {name: {"opts": opts, "speed_cpu_s": [], "bench_pen_m": 0.0} for name, opts in settings}
    for name, opts in settings:
        st, _, _, _ = run([bsim, "--stand"], opts)
        res[name]["mass_kg"] = st["total_mass_kg"]
        res[name]["sum_fz_over_mg"] = st["sum_fz_n"] / (st["total_mass_kg"] * 9.81)
        res[name]["stand_pen_m"] = st["max_foot_penetration_m"]
    for _ in range(RUNS):
        for name, opts in settings:
            j, _, _, _ = run([bsim, "--once", "0.11"], opts)
            res[name]["speed_cpu_s"].append(j["cpu_time_s"])
            res[name]["bench_pen_m"] = max(res[name]["bench_pen_m"], j["max_foot_penetration_m"])
    print("ode-eval: %d settings: stand and speed done (%.0f s), now %d trials" % (
        len(settings), time.monotonic() - t_start, len(settings) * (2 * SEEDS + 1)), flush=True)
    with cf.ThreadPoolExecutor(max_workers=JOBS) as ex:
        futs = {}
        for name, opts in settings:
            for label, extra in PAPER:
                for seed in range(1, SEEDS + 1):
                    futs[ex.submit(trial, opts, extra, seed)] = (name, label, seed)
            futs[ex.submit(trial, opts, [], 1)] = (name, "det", 1)
        for f in cf.as_completed(futs):
            name, label, seed = futs[f]
            out, ev, line = f.result()
            res[name].setdefault("trials", []).append(
                {"set": label, "seed": seed, "success": out["success"],
                 "sim_time_s": out["sim_time_s"], "wall_time_s": out["wall_time_s"],
                 "line": re.sub(r'"wall_time_s": [0-9.]+, ', "", line), **(ev or {})})
    rows = []
    for name, opts in settings:
        r = res[name]
        tr = [t for t in r["trials"] if t["set"] != "det"]
        det = [t["line"] for t in r["trials"] if t["seed"] == 1 and t["set"] in ("det", "11/9")]
        r["deterministic"] = len(det) == 2 and det[0] == det[1]
        pens = [t["max_foot_penetration_m"] for t in tr]
        r["trial_pen_median_m"] = statistics.median(pens)
        r["trial_pen_max_m"] = max(pens)
        r["anchor_err_max_m"] = max(t["max_joint_anchor_error_m"] for t in tr)
        r["axis_err_max_rad"] = max(t["max_joint_axis_error_rad"] for t in tr)
        r["trial_rtf_wall_median"] = statistics.median(t["sim_time_s"] / t["wall_time_s"] for t in tr)
        r["us_per_step_cpu"] = 1e6 * statistics.median(r["speed_cpu_s"]) / 10000
        for label, _ in PAPER:
            s = [t for t in tr if t["set"] == label]
            k = sum(1 for t in s if t["success"])
            r["success_" + label] = (k, len(s), wilson(k, len(s)))
    base = res[settings[0][0]]["us_per_step_cpu"]
    hdr = ("| setting | bench_sim us/step (CPU) | speed-up | mass kg | stand sum Fz / m g | "
           "pen. stepping mm | pen. trials median / max mm | hinge error max: anchor mm, axis deg | "
           "deterministic | same JSON as the default | 11/9 success (95 % CI) | 8/7 success (95 % CI) |")
    lines = [hdr, "|" + "---|" * (hdr.count("|") - 1)]
    ref = {(t["set"], t["seed"]): t["line"] for t in res[settings[0][0]]["trials"]}
    for name, opts in settings:
        r = res[name]
        cells = [name + (" (`%s`)" % opts if opts else ""), "%.1f" % r["us_per_step_cpu"],
                 "%.2fx" % (base / r["us_per_step_cpu"]), "%.3f" % r["mass_kg"],
                 "%.4f" % r["sum_fz_over_mg"], "%.2f" % (1e3 * r["bench_pen_m"]),
                 "%.2f / %.2f" % (1e3 * r["trial_pen_median_m"], 1e3 * r["trial_pen_max_m"]),
                 "%.3f, %.3f" % (1e3 * r["anchor_err_max_m"], math.degrees(r["axis_err_max_rad"])),
                 "yes" if r["deterministic"] else "NO"]
        same = sum(1 for t in r["trials"] if t["set"] != "det" and ref.get((t["set"], t["seed"])) == t["line"])
        r["same_as_default"] = same
        cells.append("%d/%d" % (same, sum(1 for t in r["trials"] if t["set"] != "det")))
        for label, _ in PAPER:
            k, n, (lo, hi) = r["success_" + label]
            cells.append("%d/%d (%.0f-%.0f %%)" % (k, n, 100 * lo, 100 * hi))
        lines.append("| " + " | ".join(cells) + " |")
    table = "\n".join(lines)
    with open(os.path.join(outdir, "table.md"), "w") as f:
        f.write(table + "\n")
    with open(os.path.join(outdir, "results.json"), "w") as f:
        json.dump(res, f, indent=1)
    print("ode-eval: %d settings, %d seeds x %d paper settings, %.0f s" % (
        len(settings), SEEDS, len(PAPER), time.monotonic() - t_start))
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
