"""hyq-log stats: per channel, messages, rate, time span, and what was lost.

Channels whose type has a `seq` field (robot_state_t, joint_cmd_t: +1 per message) give exact
losses: every number missing between the first and the last is one message lost; one received
twice is a duplicate; one older than the newest but missing before is late (reordered), which
takes it back out of the lost count; a jump back by more than RESTART_JUMP starts a new run (the
publisher restarted). Channels without seq: the intervals between messages' utime (the log
timestamp if the type has none); a channel is periodic if the 10th and 90th percentile
intervals are within 25 % of the median, and then an interval over 1.5 periods is a gap and the
periods it spans are an estimate of the messages lost."""
import array
import json
import sys

from . import lcmlog
from .events import format_time

RESTART_JUMP = 1000
_TRACK_LIMIT = 10000  # remember at most this many missing seq numbers per channel (for late ones)


class SeqTracker:
    def __init__(self):
        self.max = None
        self.lost = 0
        self.dups = 0
        self.late = 0
        self.restarts = 0
        self.max_burst = 0       # longest run of consecutive missing numbers
        self.max_burst_at = None  # utime of the last message before it
        self.max_utime = None     # utime of the message with the highest seq
        self.missing = set()

    def add(self, seq, utime):
        if self.max is None:
            self.max, self.max_utime = seq, utime
            return
        if seq > self.max:
            jump = seq - self.max - 1
            if jump:
                self.lost += jump
                if jump > self.max_burst:
                    self.max_burst, self.max_burst_at = jump, self.max_utime
                if len(self.missing) + jump <= _TRACK_LIMIT:
                    self.missing.update(range(self.max + 1, seq))
            self.max, self.max_utime = seq, utime
        elif seq in self.missing:
            self.missing.discard(seq)
            self.lost -= 1
            self.late += 1
        elif self.max - seq > RESTART_JUMP:
            self.restarts += 1
            self.max, self.max_utime = seq, utime
            self.missing.clear()
        else:
            self.dups += 1


class Channel:
    def __init__(self, name):
        self.name = name
        self.type = None
        self.types = set()
        self.count = 0
        self.bad = 0
        self.first_us = None
        self.last_us = None
        self.prev_us = None
        self.intervals = array.array("q")  # us; 8 bytes each, an hour at 1 kHz is 29 MB
        self.longest_us = 0
        self.longest_at_us = None
        self.seq = None
        self.loop = None  # the controller's own counters, from its last status message

    def add(self, t_us):
        if self.first_us is None:
            self.first_us = t_us
        self.last_us = t_us
        if self.prev_us is not None:
            dt = t_us - self.prev_us
            self.intervals.append(dt)
            if dt > self.longest_us:
                self.longest_us, self.longest_at_us = dt, self.prev_us
        self.prev_us = t_us


def _pct(sorted_vals, p):
    return sorted_vals[min(len(sorted_vals) - 1, int(p * len(sorted_vals)))]


def analyse(reg, path):
    chans = {}
    n_events = 0
    with lcmlog.Reader(path) as rd:
        for e in rd:
            n_events += 1
            ch = chans.get(e.channel)
            if ch is None:
                ch = chans[e.channel] = Channel(e.channel)
            ch.count += 1
            td, msg = reg.decode(e.data)
            if td is None:
                ch.bad += 1
                ch.add(e.timestamp_us)
                continue
            ch.types.add(td.name)
            ch.add(msg["utime"] if "utime" in msg else e.timestamp_us)
            if "latency_p99_us" in msg:
                ch.loop = {k: msg[k] for k in ("latency_p99_us", "latency_max_us", "overruns",
                                                "late_wakeups")}
            if "seq" in msg:
                if ch.seq is None:
                    ch.seq = SeqTracker()
                ch.seq.add(msg["seq"], msg.get("utime", e.timestamp_us))
        warnings = list(rd.warnings)
        cut_short_at, bad_events = rd.cut_short_at, rd.bad_events
    rows = []
    for name in sorted(chans):
        c = chans[name]
        span_s = (c.last_us - c.first_us) / 1e6 if c.count > 1 else 0.0
        r = {"channel": name, "type": ",".join(sorted(c.types)) or "?", "messages": c.count,
             "undecodable": c.bad, "rate_hz": (c.count - 1) / span_s if span_s > 0 else 0.0,
             "first_s": c.first_us / 1e6, "last_s": c.last_us / 1e6,
             "longest_gap_ms": c.longest_us / 1e3,
             "longest_gap_at_s": None if c.longest_at_us is None else c.longest_at_us / 1e6}
        if c.loop is not None:
            r["controller"] = c.loop
        if c.seq is not None:
            s = c.seq
            expected = c.count - s.dups + s.lost
            r.update({"loss_from": "seq", "lost": s.lost, "duplicates": s.dups, "late": s.late,
                      "restarts": s.restarts,
                      "loss_pct": 100.0 * s.lost / expected if expected else 0.0,
                      "longest_loss_msgs": s.max_burst,
                      "longest_loss_at_s": None if s.max_burst_at is None else s.max_burst_at / 1e6})
        else:
            step = max(1, len(c.intervals) // 200000)  # percentiles from a sample of them
            iv = sorted(c.intervals[::step])
            periodic = False
            if len(iv) >= 10:
                med = _pct(iv, 0.5)
                periodic = med > 0 and _pct(iv, 0.1) >= 0.75 * med and _pct(iv, 0.9) <= 1.25 * med
            if periodic:
                gaps = [d for d in c.intervals if d > 1.5 * med]
                est = sum(max(0, round(d / med) - 1) for d in gaps)
                r.update({"loss_from": "utime", "period_ms": med / 1e3, "gaps": len(gaps),
                          "lost_estimate": est})
            else:
                r.update({"loss_from": None})
        rows.append(r)
    return {"log": path, "events": n_events, "channels": rows, "warnings": warnings,
            "cut_short_at_byte": cut_short_at, "bad_events": bad_events}


def _t(t_s):
    """Seconds as in the event tail: simulated time as is, wall-clock time as local time."""
    return format_time(round(t_s * 1e6)).strip()


def print_table(res, out=sys.stdout):
    print(f"{res['log']}: {res['events']} messages on {len(res['channels'])} channels", file=out)
    hdr = ("channel", "type", "msgs", "rate_hz", "first_s", "last_s", "lost", "loss_%",
           "longest_gap_ms", "after_s")
    fmt = "%-14s %-14s %8s %8s %12s %12s %8s %7s %14s %12s"
    print(fmt % hdr, file=out)
    notes = []
    for r in res["channels"]:
        if r["loss_from"] == "seq":
            lost, pct = str(r["lost"]), "%.3f" % r["loss_pct"]
            extra = []
            if r["lost"]:
                extra.append(f"longest loss {r['longest_loss_msgs']} msgs after "
                                 f"{_t(r['longest_loss_at_s'])} s")
            for k in ("duplicates", "late", "restarts"):
                if r[k]:
                    extra.append(f"{r[k]} {k}")
            if extra:
                notes.append(f"  {r['channel']}: " + ", ".join(extra))
        elif r["loss_from"] == "utime":
            lost, pct = "~%d" % r["lost_estimate"], "-"
            notes.append(f"  {r['channel']}: no seq field; period {r['period_ms']:.3g} ms, "
                         f"{r['gaps']} gaps over 1.5 periods, ~{r['lost_estimate']} periods "
                         "without a message (lost, or never sent)")
        else:
            lost, pct = "-", "-"
        if "controller" in r:
            k = r["controller"]
            notes.append(f"  {r['channel']}: the controller's tick (its last status): latency "
                         f"from a state's arrival to its command p99 {k['latency_p99_us']} us, "
                         f"max {k['latency_max_us']} us; {k['overruns']} overruns, "
                         f"{k['late_wakeups']} late wake-ups")
        if r["undecodable"]:
            notes.append(f"  {r['channel']}: {r['undecodable']} undecodable messages")
        at = "-" if r["longest_gap_at_s"] is None else _t(r["longest_gap_at_s"])
        print(fmt % (r["channel"], r["type"], r["messages"], "%.1f" % r["rate_hz"],
                     _t(r["first_s"]), _t(r["last_s"]), lost, pct,
                     "%.1f" % r["longest_gap_ms"], at), file=out)
    if notes:
        print("notes (lost from seq where the type has one, else estimated from utime gaps):",
              file=out)
        for n in notes:
            print(n, file=out)
    for w in res["warnings"]:
        print("warning: " + w, file=out)


def print_json(res, out=sys.stdout):
    json.dump(res, out, indent=1)
    out.write("\n")
