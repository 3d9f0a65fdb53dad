#!/usr/bin/env python3
"""settled_eval: what `hyq-trial --stop-settled S` changes (`make settled-eval`, issue 15).

For each committed campaign with stored whole-run results (docs/campaigns/results/NAME), runs the
same spec with --stop-settled S added (hyq-campaign, all cores) and compares every trial's
verdict with the stored one. Before that, a few stored trials are run again in full: they must
reproduce exactly (else the binary differs from the one that made the results and the
comparison would mean nothing). Prints per campaign: trials, verdicts equal, success whole run /
early stop, simulated and wall time early / whole. Exit 1 if any verdict differs.

Environment: BIN (build/bin), SETTLED_S (3), SETTLED_CAMPAIGNS (the four below), OUT
(build/settled-eval).
"""
import gzip
import json
import os
import subprocess
import sys

TOP = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = os.environ.get("BIN", os.path.join(TOP, "build", "bin"))
HOLD_S = float(os.environ.get("SETTLED_S", "3"))
NAMES = os.environ.get("SETTLED_CAMPAIGNS",
                       "paper-8cm paper-11cm envelope envelope-frequency").split()
OUT = os.environ.get("OUT", os.path.join(TOP, "build", "settled-eval"))
IGNORED = {"wall_time_s", "transport"}  # not part of a trial's outcome


def key(params):
    return json.dumps({k: v for k, v in params.items() if k != "stop-settled"}, sort_keys=True)


def stored(name):
    path = os.path.join(TOP, "docs", "campaigns", "results", name, "results.jsonl.gz")
    with gzip.open(path, "rt") as f:
        rows = [json.loads(line) for line in f if line.strip()]
    with open(os.path.join(TOP, "docs", "campaigns", "results", name, "summary.json")) as f:
        wall_s = json.load(f)["run"]["wall_s"]
    return {key(r["params"]): r for r in rows}, wall_s


def trial(params):
    args = [os.path.join(BIN, "hyq-trial"), "--quiet"]
    for k, v in params.items():
        args += ["--" + k, str(v)]
    out = subprocess.run(args, capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def reproduces(rows, n=3):
    """The first n stored trials, run again in full: the same result, key for key."""
    for r in list(rows.values())[:n]:
        new = trial(r["params"])
        old = r["result"]
        diff = [k for k in old if k not in IGNORED and old[k] != new.get(k)]
        if diff:
            print("  stored trial %s does not reproduce (%s): rebuild the results first"
                  % (r["params"], ", ".join(diff[:5])))
            return False
    return True


def run_early(name):
    with open(os.path.join(TOP, "docs", "campaigns", name + ".json")) as f:
        spec = json.load(f)
    spec["name"] = spec.get("name", name) + " (--stop-settled %g)" % HOLD_S
    spec.setdefault("trial", {})["stop-settled"] = HOLD_S
    os.makedirs(OUT, exist_ok=True)
    spec_path = os.path.join(OUT, name + ".json")
    with open(spec_path, "w") as f:
        json.dump(spec, f, indent=1)
    out_dir = os.path.join(OUT, name)
    subprocess.run([os.path.join(BIN, "hyq-campaign"), spec_path, "--out", out_dir, "--quiet"],
                   check=True)
    with open(os.path.join(out_dir, "results.jsonl")) as f:
        rows = [json.loads(line) for line in f if line.strip()]
    with open(os.path.join(out_dir, "summary.json")) as f:
        wall_s = json.load(f)["run"]["wall_s"]
    return rows, wall_s


def main():
    print("settled_eval: --stop-settled %g against the stored whole runs" % HOLD_S)
    print("| campaign | trials | verdicts equal | success whole / early | stopped early "
          "| sim time early / whole | wall s early / whole (stored run) |")
    print("|---|---|---|---|---|---|---|")
    bad = 0
    for name in NAMES:
        whole, whole_wall = stored(name)
        if not reproduces(whole):
            return 1
        early, early_wall = run_early(name)
        same = n = s_whole = s_early = stopped = 0
        t_whole = t_early = 0.0
        for r in early:
            w = whole.get(key(r["params"]))
            if w is None or "result" not in r or "result" not in w:
                print("  %s: %s has no stored or no new result" % (name, r["params"]))
                bad += 1
                continue
            a, b = w["result"], r["result"]
            n += 1
            s_whole += bool(a["success"])
            s_early += bool(b["success"])
            stopped += bool(b.get("stopped_settled"))
            t_whole += a["sim_time_s"]
            t_early += b["sim_time_s"]
            if a["success"] == b["success"]:
                same += 1
            else:
                bad += 1
                print("  %s: verdict differs at %s: whole %s, early %s" %
                      (name, r["params"], a["success"], b["success"]))
        print("| %s | %d | %d/%d | %d / %d | %d | %.3f | %.0f / %.0f |" %
              (name, n, same, n, s_whole, s_early, stopped, t_early / t_whole if t_whole else 0,
               early_wall, whole_wall))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
