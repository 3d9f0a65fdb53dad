#!/usr/bin/python3
"""Results of make trials and make heights: progress while they run, the tables, the PNGs.

    tables.py progress --out RESULTS.jsonl --total N     one JSON result per stdin line: append
                                                         it, print "[k/N] ..." on stderr
    tables.py trials RESULTS.jsonl --png PNG             the protocol's table (stdout) and PNG
    tables.py heights RESULTS.jsonl --png PNG [--json F] success per platform height, adapt off/on
                                                         (--json: the table's numbers as JSON)
    tables.py seeds SPEC                                 the seeds SPEC names, one per line

SPEC (SEEDS= of make trials / make heights): a count N (seeds 1..N), a range A-B, or a list
A,B,C whose items may be ranges (1-3,7). Seeds are 0..2^63-1, at most 1000 of them.
A results line is {"label": ..., "result": {hyq-trial's JSON}} (trials) or
{"h_cm": H, "adapt": "on"|"off", "result": {...}} (heights).
"""
import argparse
import collections
import json
import sys
import time

MAX_SEEDS = 1000


def parse_seeds(spec):
    """The seeds of SPEC, or ValueError saying what is wrong."""
    why = (f"SEEDS='{spec}': expected a count (5: seeds 1-5), a range (1-20) or a list "
           "(1,4,9 or 1-3,7) of seeds 0..2^63-1")
    spec = spec.strip()
    if not spec:
        raise ValueError(why)
    if spec.isdigit() and "," not in spec:
        n = int(spec)
        if not 1 <= n <= MAX_SEEDS:
            raise ValueError(f"SEEDS={spec}: a count must be 1..{MAX_SEEDS}")
        return list(range(1, n + 1))
    seeds = []
    for item in spec.split(","):
        lo, sep, hi = item.strip().partition("-")
        if not lo.isdigit() or (sep and not hi.isdigit()):
            raise ValueError(why)
        a, b = int(lo), int(hi) if sep else int(lo)
        if a > b or b >= 2 ** 63:
            raise ValueError(why)
        if len(seeds) + (b - a + 1) > MAX_SEEDS:
            raise ValueError(f"SEEDS='{spec}': more than {MAX_SEEDS} seeds")
        seeds.extend(range(a, b + 1))
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"SEEDS='{spec}': a seed twice")
    return seeds


def describe(row):
    r = row["result"]
    what = row.get("label") or f"{row['h_cm']} cm adapt {row['adapt']}"
    return (f"{what:<18} seed {r['seed']:>3}  {'OK  ' if r['success'] else 'FAIL'}  feet up "
            f"{r['feet_on_platform']}  reflexes {r['reflex_per_leg']}  shank "
            f"{r['shank_contacts']:>3}  pitch {r['max_abs_pitch_deg']:5.1f}  roll "
            f"{r['max_abs_roll_deg']:5.1f}  {r['distance_m']:.2f} m  {r['sim_time_s']:.0f} s sim  "
            f"{r['wall_time_s']:.1f} s wall")


def progress(out, total):
    t0 = time.monotonic()
    k = bad = 0
    with open(out, "a") as f:
        for line in sys.stdin:
            line = line.strip()
            if not line:
                continue
            try:
                row = json.loads(line)
                text = describe(row)
            except (ValueError, KeyError, TypeError) as e:
                bad += 1
                print(f"tables: not a trial result ({e}): {line[:200]}", file=sys.stderr)
                continue
            f.write(line + "\n")
            f.flush()
            k += 1
            left = (time.monotonic() - t0) / k * (total - k)
            print(f"[{k:>{len(str(total))}}/{total}] {text}  (~{left:.0f} s left)",
                  file=sys.stderr, flush=True)
    if k != total or bad:
        print(f"tables: {k} of {total} trials gave a result", file=sys.stderr)
        return 1
    return 0


def load(path):
    with open(path) as f:
        return [json.loads(l) for l in f if l.strip()]


def table_png(png, title, header, rows, plot):
    """A figure: the plot (plot(ax)) above the table as the text shows it."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(9, 3.2 + 0.32 * len(rows)))
    ax = fig.add_axes([0.1, 0.42 if rows else 0.15, 0.85, 0.5])
    plot(ax)
    ax.set_title(title, fontsize=10)
    tab = fig.add_axes([0.02, 0.02, 0.96, 0.3])
    tab.axis("off")
    t = tab.table(cellText=rows, colLabels=header, loc="center", cellLoc="center")
    t.auto_set_font_size(False)
    t.set_fontsize(8)
    fig.savefig(png, dpi=110)
    plt.close(fig)


def trials(path, png):
    rows = load(path)
    agg = collections.OrderedDict()
    for r in rows:
        a = agg.setdefault(r["label"], [0, 0, 0, 0])
        a[0] += 1
        a[1] += r["result"]["success"]
        a[2] += r["result"]["fell"]
        a[3] += r["result"]["feet_on_platform"]
    seeds = sorted({r["result"]["seed"] for r in rows if not r["label"].startswith("flat")})
    print("\n%-18s %6s %8s %6s %14s" % ("trial", "runs", "success", "falls", "mean feet up"))
    table = []
    for k, (n, ok, fell, feet) in agg.items():
        print("%-22s %6d %5d/%-2d %6d %14.1f" % (k, n, ok, n, fell, feet / n))
        table.append([k, n, f"{ok}/{n}", fell, f"{feet / n:.1f}"])

    def plot(ax):
        steps = [k for k in agg if not k.startswith("flat")]
        groups = list(dict.fromkeys(k.rsplit(" ", 1)[0] for k in steps))
        for i, reflex in enumerate(("rfx-on", "rfx-off")):
            ys = [agg.get(f"{g} {reflex}", [0, 0])[1] / max(1, agg.get(f"{g} {reflex}", [1])[0])
                  for g in groups]
            xs = [j + (i - 0.5) * 0.35 for j in range(len(groups))]
            ax.bar(xs, ys, 0.35, label=f"reflex {reflex[4:]}",
                   color="tab:green" if reflex == "rfx-on" else "tab:gray")
        ax.set_xticks(range(len(groups)))
        ax.set_xticklabels(groups, fontsize=8)
        ax.set_xlabel("obstacle / step height [@ speed m/s]")
        ax.set_ylim(0, 1.05)
        ax.set_ylabel("success rate")
        ax.legend(fontsize=8)
    table_png(png, f"make trials: the paper's protocol and where the reflex decides, seeds "
              f"{seed_text(seeds)}",
              ["trial", "runs", "success", "falls", "mean feet up"], table, plot)
    print(f"table also in {png}")


def seed_text(seeds):
    if not seeds:
        return "-"
    if seeds == list(range(seeds[0], seeds[-1] + 1)):
        return f"{seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else str(seeds[0])
    return ",".join(map(str, seeds))


def heights(path, png, json_out=None):
    rows = load(path)
    t = collections.defaultdict(lambda: [0, 0, []])
    for r in rows:
        a = t[(r["h_cm"], r["adapt"])]
        a[0] += 1
        a[1] += r["result"]["success"]
        if r["result"]["platform_steps"] > 0:
            a[2].append(r["result"]["platform_step_length_m"])
    hs = sorted({k[0] for k in t})
    seeds = sorted({r["result"]["seed"] for r in rows})
    print("platform (cm)      " + "".join(f"{h:>9}" for h in hs))
    table = []
    for adapt in ("off", "on"):
        print(f"adapt {adapt:<3} success  " + "".join(f"{t[(h, adapt)][1]:>6}/{t[(h, adapt)][0]:<2}"
                                                     for h in hs))
        steps = [f"{100 * sum(t[(h, adapt)][2]) / len(t[(h, adapt)][2]):.1f}"
                 if t[(h, adapt)][2] else "-" for h in hs]
        print("  step on top (cm) " + "".join(f"{s:>9}" for s in steps))
        table.append([f"adapt {adapt}: success"] + [f"{t[(h, adapt)][1]}/{t[(h, adapt)][0]}"
                                                    for h in hs])
        table.append([f"adapt {adapt}: step on top (cm)"] + steps)
    highest = {}
    for adapt in ("off", "on"):
        # the highest height every run stepped up, with every lower height the same (a lucky
        # full score above a miss is listed apart: the margins are thin up there)
        full = [h for h in hs if t[(h, adapt)][0] and t[(h, adapt)][1] == t[(h, adapt)][0]]
        best = None
        for h in hs:
            if h in full:
                best = h
            else:
                break
        above = [h for h in full if best is not None and h > best]
        highest[adapt] = best
        print(f"highest platform stepped up in every run with adapt {adapt}: "
              + (f"{best} cm" if best else "none")
              + (f" (also every run above a miss: {', '.join(map(str, above))} cm)" if above else ""))

    def plot(ax):
        for adapt, c, style in (("off", "tab:gray", "s--"), ("on", "tab:blue", "o-")):
            ax.plot(hs, [t[(h, adapt)][1] / max(1, t[(h, adapt)][0]) for h in hs], style,
                    color=c, label=f"adapt {adapt}", markersize=7 if adapt == "off" else 5)
        ax.set_xlabel("platform height (cm)")
        ax.set_ylabel("success rate")
        ax.set_ylim(-0.05, 1.05)
        ax.set_xticks(hs)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    table_png(png, f"make heights: platforms stepped up (reflex on), seeds {seed_text(seeds)}",
              ["platform (cm)"] + [str(h) for h in hs], table, plot)
    print(f"table also in {png}")
    if json_out:
        cells = [{"h_cm": h, "adapt": adapt, "runs": t[(h, adapt)][0], "success": t[(h, adapt)][1],
                  "step_on_top_cm": (100 * sum(t[(h, adapt)][2]) / len(t[(h, adapt)][2])
                                     if t[(h, adapt)][2] else None)}
                 for adapt in ("off", "on") for h in hs]
        with open(json_out, "w") as f:
            json.dump({"heights_cm": hs, "seeds": seeds, "cells": cells,
                       "highest_every_run_cm": highest}, f)
            f.write("\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("progress")
    p.add_argument("--out", required=True)
    p.add_argument("--total", type=int, required=True)
    for name in ("trials", "heights"):
        p = sub.add_parser(name)
        p.add_argument("results")
        p.add_argument("--png", required=True)
        if name == "heights":
            p.add_argument("--json", help="also write the table's numbers here, as JSON")
    p = sub.add_parser("seeds")
    p.add_argument("spec")
    a = ap.parse_args()
    if a.cmd == "seeds":
        try:
            print("\n".join(map(str, parse_seeds(a.spec))))
        except ValueError as e:
            print(e, file=sys.stderr)
            return 2
        return 0
    if a.cmd == "progress":
        return progress(a.out, a.total)
    if a.cmd == "trials":
        trials(a.results, a.png)
    else:
        heights(a.results, a.png, a.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
