"""hyq-log events: the event tail, from a log or live from LCM."""
import datetime
import json
import math
import os
import re
import sys
import time

from . import UsageError, lcmlog
from .lcmdef import JOINTS, LEGS

HIDDEN_BY_DEFAULT = ("TOUCHDOWN", "LIFTOFF")  # ~11 Hz while trotting: they drown the rest
REFLEX = ("REFLEX_START", "REFLEX_END")
ALARM = ("FAULT", "SAFE_STATE", "CMD_REFUSED")
_COLOURS = {"REFLEX_START": "1;33", "REFLEX_END": "33", "FAULT": "1;31", "SAFE_STATE": "1;31",
            "CMD_REFUSED": "31", "GAIT_CHANGED": "36", "TOUCHDOWN": "2", "LIFTOFF": "2"}
# event_t.lcm: "reflex: alpha_rad, beta_rad, t_rfx_s, |F| N"
_REFLEX_VALUES = (("alpha", "deg", 180.0 / math.pi, "%.1f"), ("beta", "deg", 180.0 / math.pi, "%.1f"),
                  ("t_rfx", "s", 1.0, "%.3f"), ("|F|", "N", 1.0, "%.1f"))


class Filter:
    def __init__(self, kind_names, kinds=None, legs=None, show_all=False):
        self.kind_names = kind_names          # value -> NAME
        self.by_name = {v: k for k, v in kind_names.items()}
        self.kinds = kinds                    # set of values or None
        self.legs = legs                      # set of leg indices or None
        self.show_all = show_all
        self.json = False                     # --json: one JSON object per event
        self.shown = 0
        self.hidden = 0

    def wants(self, ev):
        if self.legs is not None and ev["leg"] not in self.legs:
            return False
        name = self.kind_names.get(ev["kind"])
        if self.kinds is not None:
            return ev["kind"] in self.kinds
        if not self.show_all and name in HIDDEN_BY_DEFAULT:
            self.hidden += 1
            return False
        return True


def parse_kinds(spec, kind_names):
    """'reflex_start,FAULT,3' -> set of kind values; UsageError naming the bad item."""
    by_name = {v: k for k, v in kind_names.items()}
    out = set()
    for item in spec.split(","):
        item = item.strip()
        if not item:
            continue
        name = item.upper()
        if name.startswith("KIND_"):
            name = name[5:]
        if name in by_name:
            out.add(by_name[name])
        elif re.fullmatch(r"-?[0-9]+", item):
            out.add(int(item))
        else:
            raise UsageError(f"unknown event kind '{item}' (kinds: "
                             f"{', '.join(kind_names[k] for k in sorted(kind_names))})")
    if not out:
        raise UsageError("--kind needs at least one kind")
    return out


def parse_legs(spec):
    out = set()
    for item in spec.split(","):
        item = item.strip().upper()
        if not item:
            continue
        if item not in LEGS:
            raise UsageError(f"unknown leg '{item}' (legs: {', '.join(LEGS)})")
        out.add(LEGS.index(item))
    if not out:
        raise UsageError("--leg needs at least one leg")
    return out


def format_time(utime_us):
    """Simulated time (small) as seconds; wall-clock time (us since 1970) as local time."""
    if utime_us > 10 ** 15:
        try:
            t = datetime.datetime.fromtimestamp(utime_us / 1e6)
            return t.strftime("%H:%M:%S.") + "%03d" % (t.microsecond // 1000)
        except (ValueError, OverflowError, OSError):  # beyond the calendar: print it as is
            pass
    return "%10.3f" % (utime_us / 1e6)


def format_event(ev, kind_names, colour=False):
    name = kind_names.get(ev["kind"], "KIND_%d" % ev["kind"])
    leg = LEGS[ev["leg"]] if 0 <= ev["leg"] < 4 else "-"
    mark = "*" if name in REFLEX else "!" if name in ALARM else " "
    vals = []
    if 0 <= ev["joint"] < 12:
        vals.append("joint " + JOINTS[ev["joint"]])
    v = ev["value"]
    if name == "REFLEX_START":
        for (label, unit, scale, fmt), x in zip(_REFLEX_VALUES, v):
            vals.append(f"{label} {fmt % (x * scale)} {unit}")
    elif any(x != 0.0 for x in v):
        vals.append("value " + " ".join("%.6g" % x for x in v))
    if ev["code"] != 0:
        vals.append("code 0x%x" % (ev["code"] & 0xFFFFFFFF) if name in ("FAULT", "CMD_REFUSED")
                    else "code %d" % ev["code"])
    body = ", ".join(vals)
    if ev["text"]:
        body = body + "  | " + ev["text"] if body else ev["text"]
    line = ("%s %s %-3s %-12s %s" % (format_time(ev["utime"]), mark, leg, name, body)).rstrip()
    if colour and name in _COLOURS:
        line = "\033[%sm%s\033[0m" % (_COLOURS[name], line)
    return line


def event_json(ev, kind_names):
    """--json: the event as one JSON object: utime, t_s, kind (its name, or KIND_N), leg (LF..RH
    or null), joint (its name or null), code, value (4 numbers), text."""
    return json.dumps({
        "utime": ev["utime"], "t_s": ev["utime"] / 1e6,
        "kind": kind_names.get(ev["kind"], "KIND_%d" % ev["kind"]),
        "leg": LEGS[ev["leg"]] if 0 <= ev["leg"] < 4 else None,
        "joint": JOINTS[ev["joint"]] if 0 <= ev["joint"] < 12 else None,
        "code": ev["code"], "value": list(ev["value"]), "text": ev["text"]})


def _show(msg, flt, colour, truth=None):
    if flt.json:
        d = json.loads(event_json(msg, flt.kind_names))
        if truth is not None:
            d["truth"] = truth
        _out(json.dumps(d))
        return
    line = format_event(msg, flt.kind_names, colour)
    if truth is not None:
        name = flt.kind_names.get(msg["kind"])
        line += (" [true]" if truth else " [FALSE]") if name == "REFLEX_START" else \
            ("" if truth else " [no contact]")
    _out(line)


def _out(line):
    sys.stdout.write(line + "\n")
    sys.stdout.flush()  # a tail: each line as it comes


def _summary(flt, extra="", bad=0):
    if flt.json:  # the counts as a JSON object on stderr
        print(json.dumps({"shown": flt.shown, "hidden": flt.hidden, "undecodable": bad}),
              file=sys.stderr)
        return
    msg = f"hyq-log: {flt.shown} events shown"
    if flt.hidden:
        msg += f", {flt.hidden} touchdown/lift-off hidden (--all shows them)"
    print(msg + extra, file=sys.stderr)


def truth_grades(path):
    """The log's reflexes and touchdowns against the simulator's truth, by hyq-grade (the sim
    rig's grader, docs/grading.md): ({(utime, leg, kind): ok}, summary), or None if the log has
    no truth channel or hyq-grade is not there."""
    import subprocess
    prog = os.environ.get("HYQ_GRADE") or "hyq-grade"
    try:
        p = subprocess.run([prog, path], capture_output=True, text=True, timeout=600)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if p.returncode != 0:
        return None
    marks, summary = {}, None
    for line in p.stdout.splitlines():
        d = json.loads(line)
        if "summary" in d:
            summary = d["summary"]
        else:
            marks[(d["utime"], LEGS.index(d["leg"]), d["kind"])] = d["ok"]
    return marks, summary


def truth_text(s):
    """The summary line of the truth grading."""
    t, f = s["reflex_true"], s["reflex_false"]
    lat = "-" if s["touchdown_latency_median_ms"] is None else \
        f"{s['touchdown_latency_median_ms']}/{s['touchdown_latency_p95_ms']} ms"
    return (f"against the truth: reflexes {t} true, {f} false; impacts before the apex "
            f"{s['impacts']}, {s['impacts_missed']} missed; touchdown latency median/p95 {lat}, "
            f"{s['touchdowns_false']} without contact")


def _mark(ev, flt, grades):
    """' [true]' / ' [FALSE]' for a graded reflex, ' [no contact]' for a false touchdown."""
    if not grades:
        return None
    name = flt.kind_names.get(ev["kind"])
    return grades[0].get((ev["utime"], ev["leg"], name))


def from_log(reg, path, channel_re, flt, colour, max_count):
    """Print the matching events of a log (graded against the truth if it has it); returns the
    exit status."""
    event_type = reg.by_name["event_t"][0]
    bad = 0
    grades = truth_grades(path)
    with lcmlog.Reader(path) as rd:
        for e in rd:
            if not channel_re.fullmatch(e.channel):
                continue
            td, msg = reg.decode(e.data)
            if td is not event_type:
                bad += 1
                if bad <= 5:
                    print(f"hyq-log: event {e.eventnum} on {e.channel}: not an event_t "
                          f"({msg})", file=sys.stderr)
                continue
            if flt.wants(msg):
                _show(msg, flt, colour, _mark(msg, flt, grades))
                flt.shown += 1
                if max_count and flt.shown >= max_count:
                    break
        for w in rd.warnings:
            print("hyq-log: " + w, file=sys.stderr)
    if grades and grades[1]:
        if flt.json:
            _out(json.dumps({"truth": grades[1]}))
        else:
            _out(truth_text(grades[1]))
    _summary(flt, f", {bad} undecodable messages" if bad else "", bad)
    return 0


def live(reg, url, channel_re_text, flt, colour, max_count, timeout_s):
    """Print matching events as they arrive on LCM until Ctrl-C, --count or --timeout."""
    try:
        import lcm
    except ImportError:
        print("hyq-log: live mode needs the LCM Python binding: build/venv/bin/pip install lcm "
              "(tools/deps.sh installs it)", file=sys.stderr)
        return 1
    event_type = reg.by_name["event_t"][0]
    env = os.environ.get("LCM_DEFAULT_URL")
    shown_url = url or (f"{env} (LCM_DEFAULT_URL)" if env else
                        "LCM's default udpm://239.255.76.67:7667?ttl=0")
    try:
        lc = lcm.LCM(url) if url else lcm.LCM()
    except Exception as e:  # the binding raises a bare RuntimeError or IOError
        print(f"hyq-log: cannot open LCM ({shown_url}): {e}. If the URL is right, the usual "
              "cause is a host without a multicast route: `ip route add 224.0.0.0/4 dev lo` "
              "(as root) adds one.", file=sys.stderr)
        return 1
    state = {"bad": 0, "done": False}

    def on_msg(channel, data):
        td, msg = reg.decode(data)
        if td is not event_type:
            state["bad"] += 1
            if state["bad"] <= 5:
                name = "".join(c if c.isprintable() else "\ufffd" for c in channel)
                print(f"hyq-log: message on {name}: not an event_t ({msg})", file=sys.stderr)
            return
        if flt.wants(msg) and not state["done"]:
            _show(msg, flt, colour)
            flt.shown += 1
            if max_count and flt.shown >= max_count:
                state["done"] = True

    lc.subscribe(channel_re_text, on_msg)
    print(f"hyq-log: listening on {shown_url}, channel {channel_re_text}", file=sys.stderr)
    sys.stderr.flush()
    deadline = time.monotonic() + timeout_s if timeout_s else None
    try:
        while not state["done"]:
            wait_ms = 200
            if deadline is not None:
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                wait_ms = max(1, min(wait_ms, int(left * 1000)))
            lc.handle_timeout(wait_ms)
    except KeyboardInterrupt:
        pass
    _summary(flt, f", {state['bad']} undecodable messages" if state["bad"] else "", state["bad"])
    return 0
