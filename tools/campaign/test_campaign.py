"""Unit tests of hyq-campaign's parts (python3 -m unittest, run by check_campaign_units.sh). The
option table is read from the real hyq-trial ($HYQ_TRIAL) where one is given."""

import json
import os
import stat
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from hyqcampaign import options, report  # noqa: E402
from hyqcampaign.spec import Spec, SpecError, key_of, trial_argv  # noqa: E402

# A --help of a hyq-trial with options it does not have yet (the physical domain of issue 12), in
# the same layout, to show that new options are picked up without a change here.
FUTURE_HELP = """usage: hyq-trial [options]
  --obstacle-height M    platform height, 0 = flat ground (default 0.11)
  --obstacle-distance M  world x of the platform face (default 0.65; trunk starts near x = 0)
  --speed M/S            forward speed
  --reflex on|off        elevator reflex
  --friction MU          ground and platform friction coefficient
                         (default 0.8)
  --payload KG           mass added to the trunk (default 0)
  --payload-offset X,Y,Z payload position from the trunk COM, m
  --valve-lag S          valve response lag (default 0.005)
  --seed N               seeds the start position
  --config FILE          controller config
  --print-config         print the documented config
  --quiet                only the JSON line
Last stdout line: JSON {success, ...}
"""


def opts_future():
    return options.parse_help(FUTURE_HELP)


class TestHelpParsing(unittest.TestCase):
    def test_types_and_defaults(self):
        o = opts_future()
        self.assertEqual(list(o)[:4], ["obstacle-height", "obstacle-distance", "speed", "reflex"])
        self.assertEqual(o["obstacle-height"].type, "number")
        self.assertEqual(o["obstacle-height"].default, 0.11)
        self.assertEqual(o["speed"].type, "number")
        self.assertIsNone(o["speed"].default)
        self.assertEqual(o["reflex"].type, "choice")
        self.assertEqual(o["reflex"].choices, ["on", "off"])
        self.assertEqual(o["friction"].type, "number")
        self.assertEqual(o["friction"].default, 0.8)  # from the continuation line
        self.assertEqual(o["payload-offset"].type, "string")
        self.assertEqual(o["seed"].type, "int")
        self.assertEqual(o["config"].type, "string")
        self.assertEqual(o["quiet"].type, "flag")
        self.assertEqual(o["print-config"].type, "flag")
        self.assertNotIn("usage", o)

    def test_real_help(self):
        trial = os.environ.get("HYQ_TRIAL")
        if not trial:
            self.skipTest("HYQ_TRIAL not set")
        o = options.discover(trial)
        for name, t in (("obstacle-height", "number"), ("speed", "number"), ("reflex", "choice"),
                        ("seed", "int"), ("duration", "number"), ("quiet", "flag")):
            self.assertIn(name, o)
            self.assertEqual(o[name].type, t, name)

    def test_list_options_preferred(self):
        listing = [{"name": "speed", "type": "number", "min": 0, "max": 0.3, "default": 0.1},
                   {"name": "reflex", "type": "choice", "choices": ["on", "off"]},
                   {"name": "seed", "type": "int"}]
        with tempfile.TemporaryDirectory() as d:
            prog = os.path.join(d, "trial")
            with open(prog, "w") as f:
                f.write("#!/bin/sh\ncase $1 in\n"
                        "--help) echo '  --speed M/S   speed'; echo '  --list-options   JSON';;\n"
                        f"--list-options) echo '{json.dumps(listing)}';;\nesac\n")
            os.chmod(prog, stat.S_IRWXU)
            o = options.discover(prog)
        self.assertEqual(set(o), {"speed", "reflex", "seed"})
        self.assertEqual(o["speed"].max, 0.3)
        with self.assertRaisesRegex(SpecError, r"grid.speed\[1\].*above"):
            Spec({"grid": {"speed": [0.1, 0.5]}, "seeds": [1]}, o)


class TestSpec(unittest.TestCase):
    def test_expansion(self):
        raw = {"trial": {"obstacle-height": 0.08}, "grid": {"speed": [0.1, 0.2], "reflex": ["on", "off"]},
               "seeds": {"from": 3, "count": 2}}
        s = Spec(raw, opts_future())
        trials, dropped = s.trials()
        self.assertEqual(dropped, 0)
        self.assertEqual(len(trials), 8)
        self.assertEqual(len({key_of(p) for p in trials}), 8)
        self.assertEqual(trials[0], {"obstacle-height": 0.08, "speed": 0.1, "reflex": "on", "seed": 3})
        self.assertEqual({p["seed"] for p in trials[:4]}, {3})  # seeds outermost
        self.assertEqual(trial_argv(trials[0], s.options),
                         ["--quiet", "--obstacle-height", "0.08", "--reflex", "on", "--seed", "3",
                          "--speed", "0.1"])

    def test_random_reproducible(self):
        raw = {"random": {"n": 50, "seed": 7, "ranges": {"speed": [0.05, 0.3], "seed": [1, 10 ** 6]}},
               "trial": {"reflex": "on"}}
        a, _ = Spec(raw, opts_future()).trials()
        b, _ = Spec(json.loads(json.dumps(raw)), opts_future()).trials()
        self.assertEqual(a, b)
        raw["random"]["seed"] = 8
        c, _ = Spec(raw, opts_future()).trials()
        self.assertNotEqual(a, c)
        speeds = [p["speed"] for p in a]
        self.assertTrue(all(0.05 <= v <= 0.3 for v in speeds))
        self.assertGreater(max(speeds) - min(speeds), 0.15)  # spread over the range
        self.assertTrue(all(isinstance(p["seed"], int) for p in a))

    def test_errors_name_the_key(self):
        o = opts_future()
        cases = [
            ({"trial": {"sped": 1}, "seeds": [1]}, r"^trial\.sped:.*did you mean 'speed'"),
            ({"gird": {}, "seeds": [1]}, r"^gird: unknown key"),
            ({"grid": {"speed": []}, "seeds": [1]}, r"^grid\.speed: empty"),
            ({"grid": {"speed": [0.1, "x"]}, "seeds": [1]}, r"^grid\.speed\[1\]: .*number"),
            ({"grid": {"speed": [0.1, 0.1]}, "seeds": [1]}, r"^grid\.speed: .*twice"),
            ({"random": {"n": 5, "seed": 1, "ranges": {"speed": [0.3, 0.1]}}, "seeds": [1]},
             r"^random\.ranges\.speed: empty range"),
            ({"random": {"n": 5, "seed": 1, "ranges": {"speed": []}}, "seeds": [1]},
             r"^random\.ranges\.speed: empty range"),
            ({"random": {"n": 5, "seed": 1, "ranges": {"reflex": [0, 1]}}, "seeds": [1]},
             r"^random\.ranges\.reflex: "),
            ({"random": {"n": 0, "seed": 1, "ranges": {"speed": [0, 1]}}, "seeds": [1]}, r"^random\.n: "),
            ({"random": {"n": 2, "ranges": {"speed": [0, 1]}}, "seeds": [1]}, r"^random\.seed: missing"),
            ({"trial": {"reflex": "maybe"}, "seeds": [1]}, r"^trial\.reflex: .*on\|off"),
            ({"trial": {"quiet": True}, "seeds": [1]}, r"^trial\.quiet: .*cannot be used"),
            ({"trial": {"--speed": 0.1}, "seeds": [1]}, r"^trial\.--speed: .*without the dashes"),
            ({"trial": {"seed": 1}, "seeds": [1]}, r"^seeds: seed is already set by trial\.seed"),
            ({"trial": {"speed": 0.1}, "grid": {"speed": [0.2]}, "seeds": [1]}, r"^grid\.speed: .*already set"),
            ({"grid": {"speed": [0.1]}}, r"^seeds: missing"),
            ({"seeds": {"from": 1}}, r"^seeds\.count: missing"),
            ({"seeds": {"from": 1, "count": 10**9}}, r"^seeds\.count: .*surely a mistake"),
            ({"random": {"n": 10**9, "seed": 1, "ranges": {"speed": [0, 1]}}, "seeds": [1]},
             r"^random\.n: .*surely a mistake"),
            ({"seeds": [1, -2]}, r"^seeds\[1\]: "),
            ({"seeds": "1-5"}, r"^seeds: a list"),
            ({"seeds": [1], "compare": "reflex"}, r"^compare: "),
            ({"seeds": [1], "grid": {"speed": [0.1]}, "by": ["reflex"]}, r"^by\[0\]: "),
            ({"seeds": [1], "trial": {"payload-offset": 3}}, r"^trial\.payload-offset: .*string"),
        ]
        for raw, pattern in cases:
            with self.subTest(raw=raw):
                with self.assertRaisesRegex(SpecError, pattern):
                    Spec(raw, o)


class TestReport(unittest.TestCase):
    def test_wilson(self):
        self.assertIsNone(report.wilson(0, 0))
        lo, hi = report.wilson(0, 10)
        self.assertAlmostEqual(lo, 0.0)
        self.assertAlmostEqual(hi, 0.2775, places=4)
        lo, hi = report.wilson(5, 10)
        self.assertAlmostEqual(lo, 0.2366, places=4)
        self.assertAlmostEqual(hi, 0.7634, places=4)
        lo, hi = report.wilson(294, 300)
        self.assertAlmostEqual(lo, 0.9570, places=3)
        self.assertAlmostEqual(hi, 0.9908, places=3)

    def test_classify(self):
        base = {"fell": False, "safe_state": False, "obstacle_height_m": 0.11, "up_time_s": [4, 4, 13, 13]}
        cases = [
            ({"fell": True, "up_time_s": [-1, -1, -1, -1]}, "fell-front"),
            ({"fell": True, "up_time_s": [4.0, 3.9, -1, 12.0]}, "fell-hind"),
            ({"fell": True}, "fell-top"),
            ({"safe_state": True, "up_time_s": [4.0, -1, -1, -1]}, "safe-state-front"),
            ({"up_time_s": [4.0, 3.9, 12.0, -1]}, "stalled-hind"),
            ({"up_time_s": [-1, 3.9, -1, -1]}, "stalled-front"),
            ({"fell": True, "obstacle_height_m": 0.0}, "fell-flat"),
            ({"collapsed": True, "up_time_s": [-1, -1, -1, -1]}, "fell-front"),
        ]
        for change, want in cases:
            r = dict(base)
            r.update(change)
            self.assertEqual(report.classify(r), want, change)
        self.assertEqual(report.classify({"success": False}), "unclassified")

    def test_summary_cells_and_bins(self):
        o = opts_future()
        s = Spec({"random": {"n": 4, "seed": 1, "ranges": {"speed": [0.0, 0.3]}}, "grid": {"reflex": ["on", "off"]},
                  "seeds": [1]}, o)
        rows = [
            {"params": {"speed": 0.05, "reflex": "on", "seed": 1}, "result": {"success": True}},
            {"params": {"speed": 0.25, "reflex": "on", "seed": 1}, "result": {"success": True}},
            {"params": {"speed": 0.25, "reflex": "off", "seed": 1},
             "result": {"success": False, "fell": True, "up_time_s": [1, -1, -1, -1], "obstacle_height_m": 0.1}},
            {"params": {"speed": 0.05, "reflex": "off", "seed": 1}, "error": {"exit": 1, "message": "x"}},
        ]
        sm = report.summarize(s, rows, 8, [("speed", 2)], "reflex")
        self.assertEqual((sm["success"], sm["failure"], sm["error"], sm["missing"]), (2, 1, 1, 4))
        cells = {(c["cell"]["speed"], c["cell"]["reflex"]): c for c in sm["cells"]}
        self.assertEqual(set(cells), {("0-0.15", "on"), ("0-0.15", "off"), ("0.15-0.3", "on"), ("0.15-0.3", "off")})
        self.assertEqual(cells[("0.15-0.3", "off")]["failures"], {"fell-front": 1})
        self.assertEqual(cells[("0-0.15", "off")]["error"], 1)
        self.assertEqual(cells[("0-0.15", "off")]["n"], 0)
        self.assertEqual(sm["failures"][0]["class"], "fell-front")
        text = report.table(sm)
        self.assertIn("reflex=on", text)
        self.assertIn("ERROR 1", text)


if __name__ == "__main__":
    unittest.main()
