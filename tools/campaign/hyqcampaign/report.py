"""Summary of a campaign: success rates with Wilson intervals per cell, failures classified."""

import math

Z95 = 1.959963984540054
LEGS = ("LF", "RF", "LH", "RH")  # the order of hyq-trial's per-leg arrays


def wilson(k, n, z=Z95):
    """Wilson score interval of k successes in n trials; None for n = 0."""
    if n <= 0:
        return None
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return [max(0.0, c - h), min(1.0, c + h)]


def classify(result):
    """Class of a failed trial from its JSON: WHAT-WHERE, WHAT in fell | safe-state | stalled
    (neither fell nor safe state, but not all feet up at the end), WHERE in front (a front foot
    never got up) | hind (front feet up, a hind foot never did) | top (every foot got up once)
    | flat (no platform). 'unclassified' when the JSON lacks the fields."""
    fell = result.get("fell")
    safe = result.get("safe_state")
    up = result.get("up_time_s")
    height = result.get("obstacle_height_m")
    if not isinstance(fell, bool) or not isinstance(up, list) or len(up) != len(LEGS):
        return "unclassified"
    walk = result.get("walk_on")
    if result.get("stepped_up") is True and isinstance(walk, dict):
        # up and standing, but the walk-on after it failed (sim_rig/grade.h)
        if safe is True:
            return "walkon-safe-state"
        back = walk.get("back_t_s")
        if not walk.get("done") and isinstance(back, (int, float)) and back < 0:
            return "walkon-trot-never-back"
        if not walk.get("done"):
            return "walkon-incomplete"
        if walk.get("false_reflexes", 0) > 0:
            return "walkon-false-reflex"
        if not walk.get("trot_back"):
            return "walkon-not-trot"
        return "walkon-speed"
    if fell or result.get("collapsed") is True:
        what = "fell"
    elif safe is True:
        what = "safe-state"
    else:
        what = "stalled"
    if isinstance(height, (int, float)) and height <= 0:
        return f"{what}-flat"
    got_up = [isinstance(t, (int, float)) and t >= 0 for t in up]
    if not (got_up[0] and got_up[1]):
        where = "front"
    elif not (got_up[2] and got_up[3]):
        where = "hind"
    else:
        where = "top"
    return f"{what}-{where}"


def failure_detail(result):
    """The fields a classification rests on, kept beside it."""
    keys = ("fell", "safe_state", "collapsed", "feet_on_platform", "up_time_s", "max_abs_roll_deg",
            "max_abs_pitch_deg", "distance_m", "sim_time_s", "walk_on", "reflex_false")
    return {k: result[k] for k in keys if k in result}


def _sort_key(label):
    try:
        return (0, float(label), "")
    except ValueError:
        return (1, 0.0, label)


def _fmt(v):
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


class Binner:
    """Cell label of a value of one dimension: the value itself, or its bin of BINS equal bins
    over the spec's [lo, hi]."""

    def __init__(self, name, bins, lohi):
        self.name, self.bins = name, bins
        self.lo, self.hi = lohi if lohi else (None, None)

    def label(self, v):
        if not self.bins:
            return _fmt(v)
        width = (self.hi - self.lo) / self.bins
        i = 0 if width <= 0 else min(self.bins - 1, max(0, int((v - self.lo) / width)))
        return f"{self.lo + i * width:.3g}-{self.lo + (i + 1) * width:.3g}"

    def labels(self, values):
        if not self.bins:
            return [_fmt(v) for v in values]
        return [self.label(self.lo + (i + 0.5) * (self.hi - self.lo) / self.bins) for i in range(self.bins)]


EVENT_KEYS = ("reflex_true", "reflex_false", "impacts", "impacts_missed", "touchdowns",
              "touchdowns_false", "touchdowns_dragged", "face_brushes", "face_grazes",
              "apex_contacts")


class Events:
    """The reflexes and touchdowns graded against the truth (sim_rig/event_grade.h), summed over
    trials: precision of the triggers, recall of the impacts, the touchdown latency's
    percentiles from the trials' histograms."""

    def __init__(self):
        self.n = {k: 0 for k in EVENT_KEYS}
        self.hist = {}
        # impacts by leg pair, from each trial's impact_list (the front legs' reflex answers
        # them; the hind legs' high swings carry none, firmware/stepup.c)
        self.pair = {k: 0 for k in ("front", "front_missed", "hind", "hind_missed")}

    def add(self, res):
        for k in EVENT_KEYS:
            v = res.get(k)
            if isinstance(v, int):
                self.n[k] += v
        for item in res.get("impact_list") or []:
            if isinstance(item, dict) and item.get("leg") in LEGS:
                pair = "front" if item["leg"] in ("LF", "RF") else "hind"
                self.pair[pair] += 1
                self.pair[pair + "_missed"] += not item.get("answered")
        for pair in res.get("touchdown_latency_ms_hist") or []:
            if isinstance(pair, list) and len(pair) == 2:
                self.hist[pair[0]] = self.hist.get(pair[0], 0) + pair[1]

    def percentile(self, q):
        total = sum(self.hist.values())
        if not total:
            return None
        cum = 0
        for ms in sorted(self.hist):
            cum += self.hist[ms]
            if cum >= q * total:
                return ms
        return max(self.hist)

    def summary(self):
        t, f = self.n["reflex_true"], self.n["reflex_false"]
        i, m = self.n["impacts"], self.n["impacts_missed"]
        fr, fm = self.pair["front"], self.pair["front_missed"]
        return dict(self.n,
                    impacts_front=fr, impacts_front_missed=fm, impacts_hind=self.pair["hind"],
                    impacts_hind_missed=self.pair["hind_missed"],
                    recall_front_wilson95=wilson(fr - fm, fr),
                    precision=t / (t + f) if t + f else None, precision_wilson95=wilson(t, t + f),
                    recall=(i - m) / i if i else None, recall_wilson95=wilson(i - m, i),
                    touchdown_latency_median_ms=self.percentile(0.5),
                    touchdown_latency_p95_ms=self.percentile(0.95))


def events_text(e):
    """precision T/(T+F) [interval], recall answered/impacts [interval], touchdown latency."""
    def frac(k, n, w):
        if not n:
            return "-"
        return f"{k}/{n} {100 * k / n:.1f}% [{100 * w[0]:.1f}-{100 * w[1]:.1f}]"
    t, f = e["reflex_true"], e["reflex_false"]
    i, m = e["impacts"], e["impacts_missed"]
    lat = "-" if e["touchdown_latency_median_ms"] is None else \
        f"{e['touchdown_latency_median_ms']}/{e['touchdown_latency_p95_ms']} ms"
    pairs = ""
    if e.get("impacts_front", 0) + e.get("impacts_hind", 0):
        fr, fm = e["impacts_front"], e["impacts_front_missed"]
        h, hm = e["impacts_hind"], e["impacts_hind_missed"]
        pairs = (f" (front legs {frac(fr - fm, fr, e['recall_front_wilson95'])}, hind "
                 f"{h - hm}/{h})")
    return (f"reflex precision {frac(t, t + f, e['precision_wilson95'])}, recall "
            f"{frac(i - m, i, e['recall_wilson95'])}{pairs}, touchdown latency median/p95 {lat} "
            f"({e['touchdowns']} touchdowns, {e['touchdowns_false']} false, "
            f"{e['touchdowns_dragged']} of feet that never left the ground)")


def summarize(spec, rows, planned, by, compare):
    """rows: the records of results.jsonl that belong to this spec's trials. planned: number of
    trials in the spec. by: [(option, bins)]. compare: option or None."""
    binners = [Binner(n, b, spec.ranges.get(n)) for n, b in by]
    dims = [b.name for b in binners] + ([compare] if compare else [])

    def values_of(name):
        return spec.grid.get(name, [])

    axes = {b.name: b.labels(values_of(b.name)) for b in binners}
    if compare:
        axes[compare] = [_fmt(v) for v in spec.grid[compare]]

    cells = {}
    failures, errors = [], []
    totals = {"success": 0, "failure": 0, "error": 0}
    classes = {}
    events_all, events_cell = Events(), {}
    for r in rows:
        p = r["params"]
        label = tuple([b.label(p[b.name]) for b in binners] + ([_fmt(p[compare])] if compare else []))
        c = cells.setdefault(label, {"success": 0, "failure": 0, "error": 0, "failures": {}})
        if "error" in r:
            c["error"] += 1
            totals["error"] += 1
            errors.append({"params": p, "exit": r["error"].get("exit"),
                           "timed_out": r["error"].get("timed_out", False),
                           "message": r["error"].get("message", "")})
            continue
        res = r["result"]
        events_all.add(res)
        events_cell.setdefault(label, Events()).add(res)
        if res.get("success") is True:
            c["success"] += 1
            totals["success"] += 1
        else:
            cls = classify(res)
            c["failure"] += 1
            c["failures"][cls] = c["failures"].get(cls, 0) + 1
            totals["failure"] += 1
            classes[cls] = classes.get(cls, 0) + 1
            failures.append({"params": p, "class": cls, "detail": failure_detail(res)})

    def order(label):
        # Axis order where the axis is known (grid values, bins), else by value.
        return tuple((axes[d].index(v), (0, 0.0, "")) if v in axes[d] else (len(axes[d]), _sort_key(v))
                     for d, v in zip(dims, label))

    # Grid cells that ran nothing yet are listed too (n = 0), so a table or a map has no holes
    # that look like data.
    if all(axes[d] for d in dims) and dims:
        import itertools
        for label in itertools.product(*(axes[d] for d in dims)):
            cells.setdefault(label, {"success": 0, "failure": 0, "error": 0, "failures": {}})
    out_cells = []
    for label in sorted(cells, key=order):
        c = cells[label]
        n = c["success"] + c["failure"]
        out_cells.append({"cell": dict(zip(dims, label)), "n": n, "success": c["success"],
                          "failure": c["failure"], "error": c["error"],
                          "rate": c["success"] / n if n else None,
                          "wilson95": wilson(c["success"], n), "failures": c["failures"],
                          "events": events_cell.get(label, Events()).summary()})
    n = totals["success"] + totals["failure"]
    return {
        "name": spec.name,
        "planned": planned,
        "done": len(rows),
        "missing": planned - len(rows),
        "success": totals["success"],
        "failure": totals["failure"],
        "error": totals["error"],
        "rate": totals["success"] / n if n else None,
        "wilson95": wilson(totals["success"], n),
        "by": [b.name + (f":{b.bins}" if b.bins else "") for b in binners],
        "compare": compare,
        "axes": axes,
        "cells": out_cells,
        "failure_classes": dict(sorted(classes.items(), key=lambda kv: -kv[1])),
        "events": events_all.summary(),
        "failures": failures,
        "errors": errors,
    }


def _rate_text(c):
    if not c or c["n"] == 0:
        return "-"
    lo, hi = c["wilson95"]
    return f"{c['success']}/{c['n']} {100 * c['rate']:.0f}% [{100 * lo:.0f}-{100 * hi:.0f}]"


def _class_text(c):
    parts = [f"{k} {v}" for k, v in sorted(c["failures"].items(), key=lambda kv: -kv[1])]
    if c["error"]:
        parts.append(f"ERROR {c['error']}")
    return ", ".join(parts)


def table(summary):
    """The printed table: one row per cell; with compare, its values side by side."""
    by = [b.partition(":")[0] for b in summary["by"]]
    compare = summary["compare"]
    rows = {}
    for c in summary["cells"]:
        key = tuple(c["cell"][d] for d in by)
        rows.setdefault(key, {})[c["cell"].get(compare)] = c
    cmp_vals = summary["axes"].get(compare, [None]) if compare else [None]
    head = (by + [f"{compare}={v}" if compare else "success [Wilson 95 %]" for v in cmp_vals] +
            ["reflex true/false, impacts answered/n", "failures"])
    lines = []
    for key, per in rows.items():
        cls = "; ".join(f"{compare}={v}: {_class_text(per[v])}" if compare else _class_text(per[v])
                        for v in cmp_vals if v in per and _class_text(per[v]))
        ev = [per[v].get("events") for v in cmp_vals if v in per and per[v].get("events")]
        t = sum(e["reflex_true"] for e in ev)
        f = sum(e["reflex_false"] for e in ev)
        i = sum(e["impacts"] for e in ev)
        m = sum(e["impacts_missed"] for e in ev)
        lines.append(list(key) + [_rate_text(per.get(v)) for v in cmp_vals] +
                     [f"{t}/{f}, {i - m}/{i}" if ev else "-", cls])
    if not lines:
        lines.append([""] * len(by) + ["-"] * len(cmp_vals) + ["-", ""])
    widths = [max(len(str(x)) for x in col) for col in zip(head, *lines)]
    fmt = lambda row: "  ".join(str(x).ljust(w) for x, w in zip(row, widths)).rstrip()
    out = [fmt(head), fmt(["-" * w for w in widths])] + [fmt(l) for l in lines]
    if compare:
        out.append("(each: successes/n, rate [Wilson 95 % interval])")
    tot = summary
    n = tot["success"] + tot["failure"]
    all_rate = _rate_text({"n": n, "success": tot["success"], "rate": tot["rate"], "wilson95": tot["wilson95"]})
    out.append(f"all: {all_rate}, {tot['failure']} failed, {tot['error']} errors (not counted in the rate), "
               f"{tot['missing']} not run")
    if tot["failure_classes"]:
        out.append("failures: " + ", ".join(f"{k} {v}" for k, v in tot["failure_classes"].items()))
    if tot.get("events"):
        out.append("against the truth: " + events_text(tot["events"]))
    return "\n".join(out)
