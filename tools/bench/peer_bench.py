#!/usr/bin/env python3
"""Peer benchmark: our closed-loop trial and physics-only rig beside MuJoCo on the same scenario.

Runs, interleaved (A L B C D A L B C D ...), and reports medians:
  A  hyq-trial, the 11 cm demo trial (the controller's defaults, seed 6 as `make demo`):
     real-time factor = sim_time_s / wall_time_s of its JSON
  L  the same with --transport lcm: state and command over memq:// LCM (the HAL sim backend)
     instead of the HAL mem backend: what the in-process mailbox saves
  B  bench_sim --once 0.11: the rig alone, open-loop stepping (tests/sim/stepping.h), 10 s
  C  MuJoCo, the same stepping, physics only (PD in position actuators, mujoco.rollout)
  D  MuJoCo, the same stepping with the PD loop in Python
First it checks the MJCF against the rig: total mass, standing foot forces (the same PD).
Without a usable MuJoCo (MJ_PYTHON unset or not importing mujoco) it says so and runs A, B.

usage: peer_bench.py --bin DIR --bench DIR --out DIR [--mj-python PY] [--runs N]
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
TOP = os.path.normpath(os.path.join(HERE, "..", ".."))


def child_cpu_s():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_json(cmd, what):
    """Runs cmd, returns (last stdout line as JSON, CPU seconds of the child)."""
    c0 = child_cpu_s()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    cpu = child_cpu_s() - c0
    if p.returncode not in (0, 1) or not p.stdout.strip():
        sys.stderr.write("peer_bench: %s failed (exit %d): %s\n%s" % (
            what, p.returncode, " ".join(cmd), p.stderr[-2000:]))
        sys.exit(1)
    try:
        return json.loads(p.stdout.strip().splitlines()[-1]), cpu
    except ValueError:
        sys.stderr.write("peer_bench: %s: last line is not JSON: %r\n" % (what, p.stdout[-300:]))
        sys.exit(1)


def med(v):
    return statistics.median(v) if v else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--bench", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--mj-python", default="")
    ap.add_argument("--mj-note", default="")
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args()
    if not 1 <= a.runs <= 100:
        sys.stderr.write("peer_bench: --runs must be 1..100, not %d\n" % a.runs)
        return 2
    os.makedirs(a.out, exist_ok=True)
    trial = [os.path.join(a.bin, "hyq-trial"), "--quiet", "--seed", "6"]
    bsim = os.path.join(a.bench, "bench_sim")
    have_mj = bool(a.mj_python)
    xml_pos = os.path.join(a.out, "hyq_position.xml")
    xml_mot = os.path.join(a.out, "hyq_motor.xml")
    mj_bench = os.path.join(HERE, "mj_bench.py")
    ours, _ = run_json([bsim, "--stand"], "bench_sim --stand")
    pose = ",".join("%.9g" % x for x in ours["stand_pose_rad"])

    if have_mj:
        for xml, act in ((xml_pos, "position"), (xml_mot, "motor")):
            with open(xml, "w") as f:
                subprocess.run([sys.executable, os.path.join(HERE, "gen_mjcf.py"), "--top", TOP,
                                "--actuators", act], stdout=f, check=True)
        mj, _ = run_json([a.mj_python, mj_bench, "check", xml_pos, "--stand-pose", pose],
                         "mj_bench check")
        print("MuJoCo %s (pip, venv %s); MJCF from sim_rig/urdf_table.inc + sim.cc shapes: %s"
              % (mj["mujoco"], os.path.dirname(os.path.dirname(a.mj_python)), xml_pos))
        mg = ours["total_mass_kg"] * mj["gravity_m_s2"]
        print("  model check         %12s %12s %9s" % ("ours (ODE)", "MuJoCo", "diff"))
        print("  total mass kg       %12.4f %12.4f %+8.3f%%" % (
            ours["total_mass_kg"], mj["total_mass_kg"],
            100 * (mj["total_mass_kg"] / ours["total_mass_kg"] - 1)))
        print("  stand height m      %12.5f %12.5f %+8.2fmm" % (
            ours["stand_height_m"], mj["stand_height_m"],
            1e3 * (mj["stand_height_m"] - ours["stand_height_m"])))
        for leg, name in enumerate(("LF", "RF", "LH", "RH")):
            o, m = ours["foot_fz_n"][leg], mj["foot_fz_n"][leg]
            print("  standing Fz %s N     %12.2f %12.2f %+8.2f%%" % (name, o, m, 100 * (m / o - 1)))
        print("  sum Fz / m g        %12.4f %12.4f" % (ours["sum_fz_n"] / mg, mj["sum_fz_n"] / mg))
        print("  trunk z standing m  %12.4f %12.4f %+8.2fmm  (after 3 s of PD: sag and foot slip)" % (ours["trunk_z_end_m"], mj["trunk_z_end_m"],
                                   1e3 * (mj["trunk_z_end_m"] - ours["trunk_z_end_m"])))
    else:
        print("MuJoCo: not available (%s): our figures alone" % (a.mj_note or "no venv"))

    res = {k: {"wall": [], "cpu": [], "sim": 0.0} for k in "ALBCD"}
    extra = {"pen_B": 0.0, "trial_success": []}
    t_start = time.monotonic()
    for _ in range(a.runs):
        j, cpu = run_json(trial, "hyq-trial")
        res["A"]["wall"].append(j["wall_time_s"])
        res["A"]["cpu"].append(cpu)
        res["A"]["sim"] = j["sim_time_s"]
        extra["trial_success"].append(j["success"])
        j, cpu = run_json(trial + ["--transport", "lcm"], "hyq-trial --transport lcm")
        res["L"]["wall"].append(j["wall_time_s"])
        res["L"]["cpu"].append(cpu)
        res["L"]["sim"] = j["sim_time_s"]
        j, _ = run_json([bsim, "--once", "0.11"], "bench_sim --once")
        res["B"]["wall"].append(j["wall_time_s"])
        res["B"]["cpu"].append(j["cpu_time_s"])
        res["B"]["sim"] = j["sim_time_s"]
        extra["pen_B"] = max(extra["pen_B"], j["max_foot_penetration_m"])
        if have_mj:
            for k, mode, xml in (("C", "physics", xml_pos), ("D", "pypd", xml_mot)):
                j, _ = run_json([a.mj_python, mj_bench, mode, xml, "--stand-pose", pose],
                                "mj_bench " + mode)
                res[k]["wall"].append(j["wall_time_s"])
                res[k]["cpu"].append(j["cpu_time_s"])
                res[k]["sim"] = j["sim_time_s"]
    names = {"A": "hyq-trial closed loop, 11 cm demo trial (ODE+ctl+HAL mem+grading)",
             "L": "the same over memq:// LCM (hyq-trial --transport lcm)",
             "B": "bench_sim physics only (ODE, open-loop stepping, 11 cm platform)",
             "C": "MuJoCo physics only (PD in actuators, rollout)",
             "D": "MuJoCo + PD loop in Python"}
    rtf, rtf_c = {}, {}
    print("peer bench: medians of %d interleaved runs (A L B%s ...), %.0f s" % (
        a.runs, " C D" if have_mj else "", time.monotonic() - t_start))
    print("  %-66s %8s %8s %10s %8s" % ("what", "RTF", "RTF cpu", "us/step", "range"))
    for k in "ALBCD":
        r = res[k]
        if not r["wall"]:
            continue
        w = med(r["wall"])
        rtf[k] = r["sim"] / w
        rtf_cpu = rtf_c[k] = r["sim"] / med(r["cpu"])
        print("  %s %-64s %7.1fx %7.1fx %10.1f %4.0f-%.0fx" % (
            k, names[k], rtf[k], rtf_cpu, 1e6 * w / (r["sim"] / 1e-3),
            r["sim"] / max(r["wall"]), r["sim"] / min(r["wall"])))
    print("  (A: %d/%d runs stepped up; A's CPU time includes start-up; B max foot penetration "
          "%.2f mm)" % (sum(1 for s in extra["trial_success"] if s), a.runs, 1e3 * extra["pen_B"]))
    print("  (RTF = simulated s / wall s; us/step = wall per 1 ms step; range = min-max RTF)")
    print("  mem backend / LCM (A / L, real-time factors): %.2f" % (rtf["A"] / rtf["L"]))
    if have_mj:
        print("  ratios (this run): closed loop / MuJoCo physics %.2f (issue 15: >= 0.5, goal "
              ">= 0.7); physics only / MuJoCo physics %.2f (>= 0.8); closed loop / MuJoCo+Python "
              "PD %.2f" % (rtf["A"] / rtf["C"], rtf["B"] / rtf["C"], rtf["A"] / rtf["D"]))
        print("  ratios of CPU-time RTFs: closed loop / MuJoCo physics %.2f; physics only / MuJoCo "
              "physics %.2f" % (rtf_c["A"] / rtf_c["C"], rtf_c["B"] / rtf_c["C"]))
    with open(os.path.join(a.out, "peer_bench.json"), "w") as f:
        json.dump({"runs": a.runs, "rtf_median": rtf, "rtf_cpu_median": rtf_c, "raw": res}, f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
