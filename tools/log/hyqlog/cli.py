"""Command line of hyq-log. Exit status: 0 done, 1 the input or the output failed, 2 usage."""
import argparse
import os
import re
import signal
import sys

from . import UsageError, events, lcmlog, types

USAGE = """hyq-log COMMAND ...  (hyq-log COMMAND -h for each)
  events [LOG | --lcm URL]      event tail (reflex, faults, safe state, commands), live or logged
  stats LOG                     messages, rate, gaps and losses per channel
  export LOG --format csv --out DIR      one CSV per channel
  export LOG --format mcap --out FILE    MCAP (JSON Schema + JSON) for Foxglove and the mcap library
  fig4 LOG --out PNG [--leg auto|LF|RF|LH|RH]   the paper's Fig. 4 from the status channel
  contacts LOG --out PNG [--at T] [--leg L]     one foot: what the controller felt, what the
                                                simulator says (a reflex true or false)
  view LOG --out DIR            a 3D replay: DIR/index.html, self-contained (three.js inside)
  video LOG --out FILE.mp4|.gif the same scene rendered in headless Chromium, encoded by ffmpeg"""


def _parser():
    p = argparse.ArgumentParser(prog="hyq-log", usage=USAGE,
                                description="Watch and analyse the HyQ controller's LCM traffic.")
    p.add_argument("--version", action="version",
                   version="hyq-log " + os.environ.get("HYQ_LOG_VERSION", "unknown"),
                   help="the version (git describe at build time), exit 0")
    sub = p.add_subparsers(dest="cmd", metavar="COMMAND", prog="hyq-log")  # not USAGE as prefix

    e = sub.add_parser("events", help="event tail",
                       description="Print HYQ_EVENT messages: time, leg, kind, values, text. "
                       "Without LOG, live from LCM (--lcm URL, else LCM_DEFAULT_URL, else LCM's "
                       "default udpm://239.255.76.67:7667?ttl=0). Touchdown and lift-off are "
                       "hidden unless --all or --kind asks for them. Reflex events are marked *, "
                       "faults, safe state and refused commands !, in colour on a terminal.")
    e.add_argument("log", nargs="?", metavar="LOG", help="LCM log (lcm-logger, hyq-trial --log)")
    e.add_argument("--lcm", "--lcm-url", "-l", dest="lcm", metavar="URL",
                   help="LCM URL to listen on (live; -l/--lcm-url as LCM's own tools)")
    e.add_argument("--channel", default="HYQ_EVENT", metavar="REGEX",
                   help="channel(s) carrying event_t (default HYQ_EVENT)")
    e.add_argument("--kind", metavar="K,...", help="only these kinds (names as in event_t.lcm "
                   "without KIND_, e.g. REFLEX_START,FAULT, or numbers)")
    e.add_argument("--leg", metavar="LEG,...", help="only events of these legs (LF,RF,LH,RH)")
    e.add_argument("--all", action="store_true", help="also touchdown and lift-off")
    e.add_argument("--color", choices=("auto", "always", "never"), default="auto",
                   help="colour the kinds (auto: when stdout is a terminal)")
    e.add_argument("--json", action="store_true",
                   help="one JSON object per event (utime, t_s, kind, leg, joint, code, value, "
                   "text) instead of the table, and the counts at the end as JSON on stderr "
                   "({\"shown\", \"hidden\", \"undecodable\"})")
    e.add_argument("--count", type=int, default=0, metavar="N", help="stop after N events")
    e.add_argument("--timeout", type=float, default=0.0, metavar="S",
                   help="live: stop after S seconds")

    s = sub.add_parser("stats", help="per-channel message, rate and loss statistics",
                       description="Messages, rate, first/last time, gaps and losses per channel "
                       "(losses from the seq field where the type has one).")
    s.add_argument("log", metavar="LOG")
    s.add_argument("--json", action="store_true",
                   help="machine-readable output: {log, events, channels: [one object per "
                   "channel], warnings (in words), cut_short_at_byte (null if the log is whole), "
                   "bad_events (corrupt events skipped)}")

    x = sub.add_parser("export", help="CSV or MCAP export",
                       description="Export every channel of an LCM log.")
    x.add_argument("log", metavar="LOG")
    x.add_argument("--format", required=True, choices=("csv", "mcap"))
    x.add_argument("--out", required=True, metavar="DIR|FILE",
                   help="csv: folder for one CSV per channel; mcap: the output file")

    f = sub.add_parser("fig4", help="the paper's Fig. 4 from a log",
                       description="Fig. 4 of Focchi et al.: Z of the reference, the measured "
                       "foot and the reflex component over time (reflex shaded), and the X-Z "
                       "foot path with the reflex part marked, from HYQ_STATUS (and "
                       "HYQ_SIM_TRUTH for the world frame when the log has it).")
    f.add_argument("log", metavar="LOG")
    f.add_argument("--out", required=True, metavar="PNG")
    f.add_argument("--leg", default="auto", metavar="auto|LF|RF|LH|RH[,...]",
                   help="legs to plot; auto: those whose reflex fired, else LF and RF")
    f.add_argument("--world", choices=("auto", "truth", "odometry"), default="auto",
                   help="world frame: the simulator's truth (auto when the log has "
                   "HYQ_SIM_TRUTH) or leg odometry from the status channel")
    f.add_argument("--window", metavar="T0:T1", help="time window in s (default: around the "
                   "reflexes of the plotted legs)")
    f.add_argument("--data", metavar="JSON", help="also write the plotted series as JSON")

    c = sub.add_parser("contacts", help="one foot against the simulator's truth",
                       description="One foot around one instant: its height, the controller's "
                       "force estimate beside the simulator's contact force, the controller's "
                       "swing and reflex beside the simulator's contacts (with anything, a face "
                       "or an edge, the face itself, the shank), reflex starts labelled true or "
                       "FALSE by hyq-grade (docs/grading.md). Needs HYQ_STATUS and "
                       "HYQ_SIM_TRUTH (a hyq-trial --log).")
    c.add_argument("log", metavar="LOG")
    c.add_argument("--out", required=True, metavar="PNG")
    c.add_argument("--at", type=float, metavar="T", help="the instant in s (default: the first "
                   "reflex start, of --leg if given)")
    c.add_argument("--leg", metavar="LF|RF|LH|RH", help="the foot (default: the leg of the "
                   "reflex start nearest --at)")
    c.add_argument("--span", default="0.4:0.3", metavar="BEFORE:AFTER",
                   help="seconds before and after the instant (default 0.4:0.3)")
    c.add_argument("--data", metavar="JSON", help="also write the plotted series as JSON")

    desc = ("A 3D replay of the run: the robot posed from the joint angles (HYQ_STATE) and the "
            "trunk pose of the simulator's truth (HYQ_SIM_TRUTH; without it, a robot log, from "
            "the IMU at a fixed height), the feet's contact forces, the ground and the platform, "
            "the reflexes and touchdowns (HYQ_EVENT) on a timeline and on the legs.")
    v = sub.add_parser("view", help="3D replay page (HTML)", description=desc + " Writes "
                       "DIR/index.html: one file, three.js inside, no network needed to view it.")
    vid = sub.add_parser("video", help="3D replay video (MP4 or GIF)", description=desc +
                         " Rendered frame by frame in headless Chromium (each frame stepped to "
                         "its time, not played in real time) and encoded with ffmpeg: H.264 MP4 "
                         "or GIF, as long as the run.")
    for x_ in (v, vid):
        x_.add_argument("log", metavar="LOG")
        x_.add_argument("--window", metavar="T0:T1", help="only this time window, in s")
        x_.add_argument("--trial", metavar="JSON", help="hyq-trial's result (its last line): "
                        "the platform's length and width")
    v.add_argument("--out", required=True, metavar="DIR")
    v.add_argument("--rate", type=float, default=100.0, metavar="HZ",
                   help="frames per second of the page (the log decimated; default 100)")
    vid.add_argument("--out", required=True, metavar="FILE.mp4|FILE.gif")
    vid.add_argument("--fps", type=float, default=0.0, metavar="FPS",
                     help="video frame rate (default 25 for MP4, 10 for GIF)")
    vid.add_argument("--size", default="960x540", metavar="WxH", help="frame size "
                     "(default 960x540)")
    vid.add_argument("--rate", type=float, default=0.0, metavar="HZ",
                     help="frames taken from the log per second (default max(100, FPS))")
    return p


def main(argv=None):
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # `hyq-log events | head` ends quietly
    p = _parser()
    a = p.parse_args(argv)
    if a.cmd is None:
        p.print_usage(sys.stderr)
        return 2
    try:
        reg = types.Registry()
    except types.TypesError as e:
        print(f"hyq-log: {e}", file=sys.stderr)
        return 1
    try:
        if a.cmd == "events":
            return _events(p, a, reg)
        if a.cmd == "stats":
            from . import stats
            res = stats.analyse(reg, a.log)
            (stats.print_json if a.json else stats.print_table)(res)
            return 0
        if a.cmd == "export":
            from . import export
            if a.format == "csv":
                export.to_csv(reg, a.log, a.out)
            else:
                export.to_mcap(reg, a.log, a.out)
            return 0
        if a.cmd == "fig4":
            from . import fig4
            return fig4.run(reg, a)
        if a.cmd == "contacts":
            from . import contacts
            return contacts.run(reg, a)
        if a.cmd in ("view", "video"):
            from . import view
            return (view.run_view if a.cmd == "view" else view.run_video)(reg, a)
    except lcmlog.LogError as e:
        print(f"hyq-log: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"hyq-log: {e.filename or ''}: {e.strerror}", file=sys.stderr)
        return 1
    except UsageError as e:  # bad option values found after parsing
        print(f"hyq-log {a.cmd}: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    return 2


def _events(p, a, reg):
    if a.log and a.lcm:
        raise UsageError("give a LOG or --lcm URL, not both")
    if a.count < 0 or a.timeout < 0:
        raise UsageError("--count and --timeout must not be negative")
    try:
        chan_re = re.compile(a.channel)
    except re.error as e:
        raise UsageError(f"--channel '{a.channel}': {e}") from None
    kind_names = reg.kind_names("event_t")
    kinds = events.parse_kinds(a.kind, kind_names) if a.kind else None
    legs = events.parse_legs(a.leg) if a.leg else None
    flt = events.Filter(kind_names, kinds, legs, a.all)
    flt.json = a.json
    colour = a.color == "always" or (a.color == "auto" and sys.stdout.isatty()
                                     and os.environ.get("TERM") != "dumb"
                                     and "NO_COLOR" not in os.environ)
    if a.log:
        return events.from_log(reg, a.log, chan_re, flt, colour, a.count)
    return events.live(reg, a.lcm, a.channel, flt, colour, a.count, a.timeout)
